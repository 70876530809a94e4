"""Deployment: the ONNX runtime of the student (numpy + onnxruntime only; no torch).

``pilot.deploy.export`` (which needs torch) writes the ONNX file; ``Runtime`` runs it.
"""

from pilot.deploy.runtime import ONNX_FORMAT, ONNX_SCHEMA_VERSION, Runtime, RuntimeInputError

__all__ = ["ONNX_FORMAT", "ONNX_SCHEMA_VERSION", "Runtime", "RuntimeInputError"]
