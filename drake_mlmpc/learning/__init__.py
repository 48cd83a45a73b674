"""The learned disturbance model (section III-A): data set, phi network, DAIML, numpy inference."""

from .basis import (SHIPPED_MODEL, DisturbanceBasis, LearnedDisturbance, ModelFileError,
                    load_shipped_model)
from .dataset import DatasetConfig, MetaDataset, generate_dataset
from .features import FEATURE_LIPSCHITZ, NUM_FEATURES, features, features_jacobian

__all__ = ["SHIPPED_MODEL", "DisturbanceBasis", "LearnedDisturbance", "ModelFileError",
           "load_shipped_model", "DatasetConfig", "MetaDataset", "generate_dataset",
           "FEATURE_LIPSCHITZ", "NUM_FEATURES", "features", "features_jacobian"]
