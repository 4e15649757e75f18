"""learn: activity models on fused frames.

Training (torch, extra ``train``): `train.train` -> `artifact.save_model` writes one ``.onnx``
file with the scaler folded in and `ModelMetadata` in its metadata properties. Inference
(onnxruntime only): `load_model(path, profile)` -> `OnnxModel.predict(frame)` / `.stepper()`.
Shipped models: `default_model_path(profile_name, variant)`. Scoring: `evaluate`. Whole
sequences: `HausdorffNN` (numpy).
"""

from proprio_logs.learn.defaults import default_model_path
from proprio_logs.learn.hausdorff import HausdorffNN
from proprio_logs.learn.inference import OnnxModel, Stepper, load_model
from proprio_logs.learn.metadata import MODEL_KINDS, ModelMetadata

__all__ = ["MODEL_KINDS", "HausdorffNN", "ModelMetadata", "OnnxModel", "Stepper", "default_model_path", "load_model"]
