"""Recording and inspection: the recorder node (``recorder_node``: rosbag2 directories of
MCAP files, as ``ros2 bag record`` writes them), the reader (``bag.open_recording``), the
``ros2 bag info`` text (``bag_info``) and ``hydro-inspect`` (``inspect_cli``: ``ros2 topic`` /
``ros2 bag`` for this project). Knows no machine: a machine's topics come from its interface
(:mod:`hydro_msgs_py.plugins`)."""
