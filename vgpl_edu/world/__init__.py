"""The pymunk top-down house world: layouts, generators, physics, camera and lattice."""
from .catalog import CATALOG, CATEGORY_NAMES, NUM_CLASSES, SEMANTIC_CLASSES, Category, category, label_of
from .layout import Box, House, PlacedObject, RobotStart, Room, Wall
from .generate import generate_house
from .physics import ACTION_SETS, MotionConfig, Pose, RobotWorld, action_names
from .camera import (CameraConfig, Scene, bounding_boxes, category_areas, render, target_image,
                     visibility, visible_categories)

__all__ = [
    "CATALOG", "CATEGORY_NAMES", "NUM_CLASSES", "SEMANTIC_CLASSES", "Category", "category", "label_of",
    "Box", "House", "PlacedObject", "RobotStart", "Room", "Wall", "generate_house",
    "ACTION_SETS", "MotionConfig", "Pose", "RobotWorld", "action_names",
    "CameraConfig", "Scene", "bounding_boxes", "category_areas", "render", "target_image",
    "visibility", "visible_categories",
]
