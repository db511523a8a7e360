"""Vision modules: the object recognition module of chapter 2 and its rendered data set."""
from .dataset import (DatasetConfig, DetectionDataset, box_from_pixels, box_to_pixels, build_dataset, make_splits,
                      object_crops)
from .detector import (DetectorConfig, SiameseDetector, Trunk, TrunkConfig, box_iou, detect_poses, detected_areas,
                       detection_loss, detector_area_table, evaluate_detector, fit_detector, load_detector,
                       pretrain_trunk, roc_auc, save_detector, train_detector)

__all__ = [
    "DatasetConfig", "DetectionDataset", "box_from_pixels", "box_to_pixels", "build_dataset", "make_splits",
    "object_crops", "DetectorConfig", "SiameseDetector", "Trunk", "TrunkConfig", "box_iou", "detect_poses",
    "detected_areas", "detection_loss", "detector_area_table", "evaluate_detector", "fit_detector", "load_detector",
    "pretrain_trunk", "roc_auc", "save_detector", "train_detector",
]
