"""The pressure-coupling drive's scenarios (seed 003, Ahn, Ho & Do 2011): the controller
comparison of the paper's Sect. 4 (:mod:`.compare`) and the identification experiments."""
