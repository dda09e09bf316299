"""Read a ``torch.save`` file of plain containers and float tensors with numpy, without torch.

Importing torch takes 1.5-3 s, longer than a whole interactive solve with a warm cache, and
the learned model's inference is numpy and numba only; so the checkpoint of
:class:`~cct_drake.dynamics.learned.MLPNetwork` is read here (writing and training still use
torch). The format is torch's zip archive: ``<name>/data.pkl`` is a pickle whose tensors are
``torch._utils._rebuild_tensor_v2`` calls on storages held as ``<name>/data/<key>``. The
unpickler resolves only those, float storages and ``collections.OrderedDict``; any other
global is refused, as ``torch.load(weights_only=True)`` refuses it, so reading a file never
runs code from it.
"""

from __future__ import annotations

import collections
import pickle
import zipfile

import numpy as np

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
