"""The pressure-coupling drive (seed 003, Ahn, Ho & Do 2011) as identification sees it."""
