"""Where the repository's data lives. mogbench is installed editable from its
checkout (see README), so assets, scenes and experiments are found beside the
package."""

from __future__ import annotations

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
ASSETS_DIR = REPO_ROOT / "assets"
SCENES_DIR = REPO_ROOT / "scenes"
EXPERIMENTS_DIR = REPO_ROOT / "experiments"
MODELS_DIR = Path(__file__).resolve().parent / "models"
OBJECTS_FILE = ASSETS_DIR / "objects.json"
UR5_ROBOTIQ_DIR = ASSETS_DIR / "ur5_robotiq"


def benchmark_scene_path(seed: int) -> Path:
    return SCENES_DIR / f"seed_{seed:03d}.json"
