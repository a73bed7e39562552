"""Pure numerics: tile coding, TD(lambda), GTD(lambda) (paper, Algorithms S1 and S2), and the
position GVFs of the learned look-ahead (the paper's S3).

Arrays in, arrays out; nothing here knows of plants, operators, tokens or files.
"""

from pavsig_sim.learners.gtd import DirectionalGTD, GTDLambda
from pavsig_sim.learners.position import PositionGVF, geometric_horizons
from pavsig_sim.learners.td import TDLambda
from pavsig_sim.learners.tiles import TileCoder, bin_of, to_joint_units

__all__ = [
    "DirectionalGTD",
    "GTDLambda",
    "PositionGVF",
    "TDLambda",
    "TileCoder",
    "bin_of",
    "geometric_horizons",
    "to_joint_units",
]
