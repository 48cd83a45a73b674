"""The learned disturbance model (section III-A): the data set as data, the phi network,
DAIML training and numpy inference.

A pure model package: it imports no system and no diagram (the flights that generate
D_meta are :mod:`drake_mlmpc.flight.datagen`'s), so :mod:`drake_mlmpc.systems` may import it.
"""

from .basis import (SHIPPED_MODEL, DisturbanceBasis, LearnedDisturbance, ModelFileError,
                    load_model, load_shipped_model)
from .dataset import DatasetConfig, DatasetFileError, MetaDataset
from .features import FEATURE_LIPSCHITZ, NUM_FEATURES, features, features_jacobian

__all__ = ["SHIPPED_MODEL", "DisturbanceBasis", "LearnedDisturbance", "ModelFileError",
           "load_model", "load_shipped_model", "DatasetConfig", "DatasetFileError", "MetaDataset",
           "FEATURE_LIPSCHITZ", "NUM_FEATURES", "features", "features_jacobian"]
