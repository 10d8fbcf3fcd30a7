"""The hydro contract: topic names, QoS profiles, units and message <-> domain conversions.

Every other hydro package talks to the ROS graph only through the names, profiles and
conversions defined here, so that the topic table in the README is the whole interface;
the machines themselves are plug-ins found by :mod:`hydro_msgs_py.plugins`.
"""
from hydro_msgs_py.interfaces import MachineInterface, machine_interface
from hydro_msgs_py.domain import Measurement, Reference

__all__ = ['MachineInterface', 'machine_interface', 'Measurement',
           'Reference']
