"""The two FNNs of Algorithm 1 (lines 14-16) at 1 kHz: the compiled core's inference, no scikit-learn.

A model directory (written by ``parasafe train``) holds ``weights.npz``, ``model.json`` and
``weights.bin``. Per network ("clamping": collision vs clamping, "chain": which chain is clamped)
the weights file has the input scaler (``<net>_mean``, ``<net>_scale``: StandardScaler's ``mean_``
and ``scale_``) and the layers (``<net>_W<i>``, ``<net>_b<i>``: MLPClassifier's ``coefs_[i]`` and
``intercepts_[i]``); model.json names each network's features, classes and output. The map is that
of scikit-learn's Pipeline(StandardScaler, MLPClassifier): tanh hidden units, a logistic output for
two classes, softmax for more. ``weights.bin`` is the same numbers in the file the core reads
(``write_core_weights``; format in docs/classifiers.md); the core folds both networks into one
stack of layers at construction (src/core/include/parasafe/classifier.hpp). The shipped default
model is in ``parasafe/data/classifier``.
"""

from __future__ import annotations

import json
import struct
import zlib
from importlib import resources
from pathlib import Path

import numpy as np

from .. import _core
from ..errors import InputError
from .classify import Classification
from .features import FEATURE_NAMES

MODEL_FORMAT = "parasafe fnn 1"
NETWORKS: tuple[str, ...] = tuple(_core.FNN_NETWORKS)  # "clamping", "chain": the order of the core's file
CORE_WEIGHTS = "weights.bin"  # the core's weights file in a model directory
# exp() of an output activation must neither overflow (e^709.8) nor vanish (e^-745): the core
# refuses output weights that could reach it (classifier.hpp)
MAX_ACTIVATION: float = _core.MAX_ACTIVATION


def default_model_dir() -> Path:
    return Path(str(resources.files("parasafe") / "data" / "classifier"))


def _u32(v: int) -> bytes:
    return struct.pack("<I", v)


def _text(s: str) -> bytes:
    b = s.encode()
    return _u32(len(b)) + b


def _doubles(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype="<f8").tobytes()


def core_weights(model_dir: str | Path) -> bytes:
    """The bytes of the core's weights file (docs/classifiers.md) for the model directory
    ``model_dir`` (its weights.npz and model.json). InputError naming the file for what is missing
    or malformed; the core checks the rest when it reads the file."""
    model_dir = Path(model_dir)
    meta_path, w_path = model_dir / "model.json", model_dir / "weights.npz"
    for p in (meta_path, w_path):
        if not p.is_file():
            raise InputError(f"{p}: no such file (a model directory as `parasafe train` writes it)")
    try:
        meta = json.loads(meta_path.read_text())
        networks = meta["networks"]
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise InputError(f"{meta_path}: not a model description ({exc})") from None
    out = bytearray(_core.FNN_MAGIC) + _u32(_core.FNN_VERSION) + _u32(len(NETWORKS))
    with np.load(w_path, allow_pickle=False) as arrays:
        for name in NETWORKS:
            try:
                spec = networks[name]
                n_layers, activation, output = int(spec["n_layers"]), spec["activation"], spec["output"]
                classes, features = [int(c) for c in spec["classes"]], [str(f) for f in spec["features"]]
            except (KeyError, TypeError, ValueError) as exc:
                raise InputError(f"{meta_path}: network {name!r} incomplete ({exc!r})") from None
            for what, value, known in (
                ("activation", activation, _core.FNN_ACTIVATIONS),
                ("output", output, _core.FNN_OUTPUTS),
            ):
                if value not in known:
                    raise InputError(f"{meta_path}: network {name!r} {what} {value!r}, the core runs {list(known)}")
            try:
                mean = np.asarray(arrays[f"{name}_mean"], float)
                scale = np.asarray(arrays[f"{name}_scale"], float)
                layers = [
                    (np.asarray(arrays[f"{name}_W{i}"], float), np.asarray(arrays[f"{name}_b{i}"], float))
                    for i in range(n_layers)
                ]
            except KeyError as exc:
                raise InputError(f"{w_path}: weights of network {name!r} incomplete: no {exc.args[0]}") from None
            if mean.shape != (len(features),) or scale.shape != mean.shape:
                shapes = f"{mean.shape}, {scale.shape}"
                raise InputError(f"{w_path}: network {name!r} scaler of shape {shapes} for {len(features)} features")
            for i, (W, b) in enumerate(layers):
                if W.ndim != 2 or b.shape != (W.shape[1],):
                    raise InputError(f"{w_path}: network {name!r} layer {i}: weights {W.shape} and biases {b.shape}")
            out += _text(name) + _u32(_core.FNN_ACTIVATIONS.index(activation)) + _u32(_core.FNN_OUTPUTS.index(output))
            out += _u32(len(classes)) + struct.pack(f"<{len(classes)}i", *classes)
            out += _u32(len(features)) + b"".join(_text(f) for f in features)
            out += _doubles(mean) + _doubles(scale) + _u32(n_layers)
            for W, b in layers:
                out += _u32(W.shape[0]) + _u32(W.shape[1]) + _doubles(W) + _doubles(b)
    return bytes(out + _u32(zlib.crc32(out)))


def write_core_weights(model_dir: str | Path) -> Path:
    """Write ``model_dir/weights.bin``, the core's weights file, from the directory's weights.npz and
    model.json, after the core has read it back. InputError naming the file when it cannot."""
    data = core_weights(model_dir)
    path = Path(model_dir) / CORE_WEIGHTS
    checked = _core.FnnClassifier().parse(data)
    if not checked.ok():
        raise InputError(f"{Path(model_dir) / 'weights.npz'}: {checked.detail}")
    path.write_bytes(data)
    return path


class FNNClassifier:
    """Collision vs clamping, then the clamped chain, from the vector of ``contact_features``.

    ``classify(features)`` is Algorithm 1, lines 14-16; each network reads the entries of the
    features it was trained on. The chain is reported only when the first network says clamping,
    as in Algorithm 1; its probabilities are always given. The networks are the core's
    (``parasafe._core.FnnClassifier``, read from the directory's weights.bin).
    """

    def __init__(self, model_dir: str | Path):
        model_dir = Path(model_dir)
        meta_path, w_path = model_dir / "model.json", model_dir / CORE_WEIGHTS
        if not meta_path.is_file() or not (w_path.is_file() or (model_dir / "weights.npz").is_file()):
            raise FileNotFoundError(
                f"{model_dir} is not a classifier model directory (needs model.json and "
                f"{CORE_WEIGHTS}, as written by `parasafe train`)"
            )
        meta = json.loads(meta_path.read_text())
        if meta.get("format") != MODEL_FORMAT:
            raise InputError(f"{meta_path}: format {meta.get('format')!r}, expected {MODEL_FORMAT!r}")
        if not w_path.is_file():
            raise InputError(
                f"{w_path}: no such file: `parasafe train --export-only {model_dir}` writes it from weights.npz"
            )
        self.core = _core.FnnClassifier()
        loaded = self.core.load(str(w_path))
        if not loaded.ok():
            raise InputError(f"{w_path}: {loaded.detail}")
        self.meta = meta
        self.model_dir = model_dir
        self.name = f"fnn:{model_dir.name}"
        self.features: dict[str, tuple] = {k: tuple(self.core.features(j)) for j, k in enumerate(NETWORKS)}
        self.classes: dict[str, list[int]] = {k: list(self.core.classes(j)) for j, k in enumerate(NETWORKS)}
        self._clamp_col = self.classes["clamping"].index(1)

    def __repr__(self) -> str:
        return f"FNNClassifier({str(self.model_dir)!r}, features={self.meta['feature_set']!r})"

    def classify(self, features: np.ndarray) -> Classification:
        """Algorithm 1, lines 14-16, for the vector (29,) of ``contact_features`` (FEATURE_NAMES):
        collision or clamping, and for a clamping the chain (1..3)."""
        features = np.asarray(features, float)
        if features.shape != (len(FEATURE_NAMES),):
            raise InputError(
                f"{self.name} needs the vector of contact_features {list(FEATURE_NAMES)}, got shape {features.shape}"
            )
        c = self.core.classify(features)
        p_chain = tuple(float(c.p_chain[k - 1]) for k in self.classes["chain"])
        return Classification(c.clamping, c.chain if c.clamping else None, c.p_clamping, p_chain)

    def predict_proba(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(p_clamping (n,), p_chain (n, 3)) for rows X (n, 29) of contact_features: the map of
        ``classify``, on many inputs at once (evaluation)."""
        X = np.asarray(X, float)
        if X.ndim != 2 or X.shape[1] != len(FEATURE_NAMES):
            raise InputError(f"{self.name}: X must have the columns {list(FEATURE_NAMES)}, got shape {X.shape}")
        P_clamp, P_chain = self.core.probabilities(np.ascontiguousarray(X))
        return P_clamp[:, self._clamp_col], P_chain


def load_classifier(path: str | Path | None = None) -> FNNClassifier:
    """The FNN classifiers of a model directory, or the shipped default model (``path=None``)."""
    return FNNClassifier(default_model_dir() if path is None else path)
