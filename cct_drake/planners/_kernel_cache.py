"""The RRT kernel specialised per model and cached on disk, so it compiles once per machine.

The kernel of :mod:`cct_drake.planners._rrt_kernel` takes the model's numba step function as
its first argument. Numba cannot reuse such a function across processes: the argument's type
is the dispatcher's, which numba names by the function's address in memory, so a second
process never finds the cached code (and a cached wrapper that passes the step on is refused
for using a "dynamic global"). Every process used to compile the kernel anew (6 s on an idle
2-core machine, 18 s on a loaded one). Here each step function gets its own small module,
generated into the cache directory, whose source imports the step function by its module and
qualified name and holds the kernel's code with ``step`` as a module global and
``@nb.njit(cache=True)``; numba then caches the specialised kernel like any other function of
a file. The generated code is the template's own syntax tree minus the ``step`` parameter, so
the specialised kernel performs the same floating-point operations and draws the same random
numbers as the template.

Why not the alternatives: numba's first-class function types lower the function as an
address known only at run time, which disables caching too, and call it through a pointer
that cannot be inlined; ahead-of-time compilation (``numba.pycc``) is deprecated and would
need a build step per model, which breaks the one-file story of adding a model. A generated
module works for any step function that can be imported by name, a user's own file included.

Numba's cache is keyed by the generated file and does not notice changes in the modules the
kernel calls, so the file name carries a hash of the template, of :mod:`cct_drake.geometry`
and :mod:`cct_drake.polygon_distance`, of this generator and of the step function's own
module: any change of that code gives a new file and a fresh compile (stale files are
harmless; the directory can be deleted at any time).

The directory is ``$CCT_DRAKE_CACHE_DIR`` if set, else ``cct_drake`` in the user's cache
directory (``$XDG_CACHE_HOME`` or ``~/.cache``); with its first kernel it gets a ``.gitignore``
of ``*``, as pytest's cache does, so a cache inside a checkout is no part of it (nor of what
linters read). A step function that cannot be imported by name (defined in ``__main__``, a
notebook or a function body), or a cache directory that cannot be written, falls back to the
uncached template with a one-line warning.
"""

from __future__ import annotations

import ast
import hashlib
import importlib.util
import inspect
import logging
import os
import sys
from contextlib import contextmanager
from functools import cache, partial
from pathlib import Path

from numba.core import event as numba_event

from cct_drake import geometry, polygon_distance
from cct_drake.planners import _rrt_kernel

logger = logging.getLogger(__name__)

CACHE_ENV = "CCT_DRAKE_CACHE_DIR"


def cache_dir() -> Path:
    """Where the generated kernels and their compiled code live."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "cct_drake"


@cache
def rrt_kernel_for(step):
    """The RRT kernel for ``step``, called with the template's arguments after ``step``.

    Returns the specialised, disk-cached kernel; or, with a one-line warning, the template
    bound to ``step`` when the step function cannot be imported by name or the cache cannot
    be written. The result is kept for the life of the process.
    """
    name = f"{step.py_func.__module__}.{step.py_func.__qualname__}"
    reason = _not_importable(step)
    if reason is None:
        try:
            return _load(step)
        except OSError as err:
            reason = f"cannot write the cache in {cache_dir()} ({err.strerror or err})"
    logger.warning("cct_drake: the RRT for %s is compiled in every process: %s", name, reason)
    return partial(_rrt_kernel.rrt_kernel, step)


@contextmanager
def compile_notice(kernel, model_name: str):
    """Within the block, log (INFO) that the RRT is being compiled when ``kernel`` compiles.

    Numba's compile event fires only when no cached code is found, just before compiling, so
    a caller (the command line shows INFO records) hears about the wait only when there is
    one.
    """
    uncached = isinstance(kernel, partial)
    dispatcher = kernel.func if uncached else kernel
    when = "" if uncached else "first run on this machine, "
    message = f"compiling the RRT for {model_name} ({when}5-20 s)"

    class Notice(numba_event.Listener):
        def on_start(self, event):
            if event.data["dispatcher"] is dispatcher:
                logger.info(message)

        def on_end(self, event):
            pass

    with numba_event.install_listener("numba:compile", Notice()):
        yield


def _not_importable(step) -> str | None:
    """Why ``step`` cannot be imported by its name from another process, or None."""
    module, qualname = step.py_func.__module__, step.py_func.__qualname__
    if module == "__main__" or "." in qualname or "<" in qualname:
        return f"{module}.{qualname} cannot be imported by name (define it at the top of a module)"
    if getattr(sys.modules.get(module), qualname, None) is not step:
        return f"{module}.{qualname} is not the step function imported under that name"
    if inspect.getsourcefile(sys.modules[module]) is None:
        return f"{module} has no source file (the cache is keyed by its source)"
    return None


def _load(step):
    """The kernel of ``step``'s generated module, imported (numba loads or compiles it later)."""
    path = _generated_file(step)
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except RuntimeError as err:  # numba: no writable location for the compiled code
        raise OSError(str(err)) from None
    sys.modules[path.stem] = module
    return module.rrt_kernel


def _generated_file(step) -> Path:
    """The generated module of ``step`` (written when missing; the source is deterministic)."""
    module, qualname = step.py_func.__module__, step.py_func.__qualname__
    digest = hashlib.sha256()
    for source_module in (_rrt_kernel, geometry, polygon_distance, sys.modules[__name__],
                          sys.modules[module]):
        digest.update(Path(inspect.getsourcefile(source_module)).read_bytes())
    stem = f"rrt_{module.replace('.', '_')}_{qualname}_{digest.hexdigest()[:16]}"
    path = cache_dir() / f"{stem}.py"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        ignore = path.parent / ".gitignore"
        if not ignore.exists():
            ignore.write_text("# written by cct_drake: generated RRT kernels\n*\n")
        # Written aside, then linked into place only if still absent: a concurrent process
        # never imports half a file, nor sees the file change under numba's cache index
        # (which records the source's modification time).
        aside = path.with_suffix(f".{os.getpid()}.tmp")
        aside.write_text(_specialised_source(module, qualname))
        try:
            os.link(aside, path)
        except FileExistsError:
            pass
        finally:
            aside.unlink()
    return path


def _specialised_source(module: str, qualname: str) -> str:
    """Source of a module defining ``rrt_kernel`` with ``step`` = ``module.qualname``."""
    tree = ast.parse(inspect.getsource(_rrt_kernel))
    kernel = next(node for node in tree.body
                  if isinstance(node, ast.FunctionDef) and node.name == "rrt_kernel")
    if kernel.args.args[0].arg != "step":
        raise AssertionError("the RRT kernel template must take the step function first")
    del kernel.args.args[0]
    kernel.decorator_list = [ast.parse("nb.njit(cache=True)", mode="eval").body]
    names = sorted(set(_rrt_kernel.rrt_kernel.py_func.__code__.co_names)
                   & set(vars(_rrt_kernel)))
    return "\n".join([
        f'"""The RRT kernel of {_rrt_kernel.__name__} for {module}.{qualname}; generated by',
        f'{__name__}, do not edit."""',
        "import numba as nb",
        f"from {_rrt_kernel.__name__} import {', '.join(names)}",
        f"from {module} import {qualname} as step",
        "",
        "",
        ast.unparse(kernel),
        "",
    ])
