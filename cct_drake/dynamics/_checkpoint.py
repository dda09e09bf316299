"""Checkpoints of the learned model's network: written with torch, read with numpy alone.

A checkpoint is a ``torch.save`` of a plain dict: a JSON header string (:data:`FORMAT`, the
layer sizes, the activation, the state inputs, free metadata) and named float64 tensors
(``in_mean``, ``in_std``, ``out_mean``, ``out_std``, ``layer<i>.weight``, ``layer<i>.bias``).
:func:`save_network` writes one; :func:`load_network_fields` reads one back.

Importing torch takes 1.5-3 s, longer than a whole interactive solve with a warm cache, and
the learned model's inference is numpy and numba only; so the checkpoint of
:class:`~cct_drake.dynamics.mlp.MLPNetwork` is read here without torch (writing and training
still use it). The format is torch's zip archive: ``<name>/data.pkl`` is a pickle whose tensors are
``torch._utils._rebuild_tensor_v2`` calls on storages held as ``<name>/data/<key>``. The
unpickler resolves only those, float storages and ``collections.OrderedDict``; any other
global is refused, as ``torch.load(weights_only=True)`` refuses it, so reading a file never
runs code from it.
"""

from __future__ import annotations

import collections
import json
import pickle
import zipfile
from pathlib import Path

import numpy as np

FORMAT = "cct_drake.increment-mlp/1"

_STORAGES = {"DoubleStorage": "f8", "FloatStorage": "f4"}
"""torch's storage classes that may hold tensors, and their numpy element type."""


def _rebuild_tensor(storage, offset, size, stride, *_):
    """Numpy twin of ``torch._utils._rebuild_tensor_v2`` (strides count elements)."""
    view = np.lib.stride_tricks.as_strided(
        storage[offset:], tuple(size), tuple(s * storage.itemsize for s in stride))
    return view.astype(np.float64)


class _Unpickler(pickle.Unpickler):
    def __init__(self, archive: zipfile.ZipFile, prefix: str, byteorder: str):
        super().__init__(archive.open(f"{prefix}data.pkl"))
        self._archive, self._prefix, self._byteorder = archive, prefix, byteorder

    def find_class(self, module, name):
        if (module, name) == ("torch._utils", "_rebuild_tensor_v2"):
            return _rebuild_tensor
        if module == "torch" and name in _STORAGES:
            return name
        if (module, name) == ("collections", "OrderedDict"):
            return collections.OrderedDict
        raise pickle.UnpicklingError(f"refusing to load global {module}.{name}")

    def persistent_load(self, pid):
        kind, storage, key, _location, numel = pid
        if kind != "storage" or storage not in _STORAGES:
            raise pickle.UnpicklingError(f"unsupported storage {pid!r}")
        dtype = np.dtype(_STORAGES[storage]).newbyteorder(self._byteorder)
        data = self._archive.read(f"{self._prefix}data/{key}")
        return np.frombuffer(data, dtype, count=numel)


def read_checkpoint(path):
    """The object saved in ``path`` by ``torch.save``, with every tensor a float64 array.

    Raises
    ------
    ValueError
        The file is not such an archive, or holds anything but containers and float tensors.
    """
    try:
        with zipfile.ZipFile(path) as archive:
            prefix = archive.namelist()[0].split("/")[0] + "/"
            byteorder = "<"
            if f"{prefix}byteorder" in archive.namelist():
                byteorder = {"little": "<", "big": ">"}[archive.read(f"{prefix}byteorder")
                                                       .decode().strip()]
            return _Unpickler(archive, prefix, byteorder).load()
    except (zipfile.BadZipFile, pickle.UnpicklingError, KeyError, IndexError, EOFError,
            TypeError, ValueError) as err:
        raise ValueError(f"{type(err).__name__}: {err}") from None


def save_network(network, path) -> None:
    """Write ``network`` (an :class:`~cct_drake.dynamics.mlp.MLPNetwork`) to ``path``."""
    import torch

    header = {"format": FORMAT, "sizes": network.sizes, "activation": "tanh",
              "state_inputs": list(network.state_inputs), "metadata": network.metadata}
    tensors = {"in_mean": network.in_mean, "in_std": network.in_std,
               "out_mean": network.out_mean, "out_std": network.out_std}
    for i, (w, b) in enumerate(zip(network.weights, network.biases, strict=True)):
        tensors[f"layer{i}.weight"], tensors[f"layer{i}.bias"] = w, b
    torch.save({"header": json.dumps(header),
                "tensors": {k: torch.from_numpy(v.copy()) for k, v in tensors.items()}},
               Path(path))


def load_network_fields(path) -> dict:
    """The :class:`~cct_drake.dynamics.mlp.MLPNetwork` fields stored in ``path``, by name.

    Raises
    ------
    ValueError
        ``path`` is not a checkpoint of this format, or lacks one of its tensors.
    """
    path = Path(path)
    try:
        data = read_checkpoint(path)
        header = json.loads(data["header"])
        tensors = dict(data["tensors"])
    except (ValueError, KeyError, TypeError) as err:
        raise ValueError(f"{path}: not a cct_drake MLP checkpoint ({err})") from None
    if header.get("format") != FORMAT or header.get("activation") != "tanh":
        raise ValueError(f"{path}: unsupported checkpoint format {header.get('format')!r}")
    n_layers = len(header["sizes"]) - 1
    try:
        return {
            "state_inputs": tuple(header["state_inputs"]),
            "weights": tuple(tensors[f"layer{i}.weight"] for i in range(n_layers)),
            "biases": tuple(tensors[f"layer{i}.bias"] for i in range(n_layers)),
            "in_mean": tensors["in_mean"], "in_std": tensors["in_std"],
            "out_mean": tensors["out_mean"], "out_std": tensors["out_std"],
            "metadata": header.get("metadata", {}),
        }
    except KeyError as err:
        raise ValueError(f"{path}: checkpoint lacks tensor {err}") from None
