"""Resolve the mesh filenames of a URDF to files on disk.

A URDF names its meshes as ``package://pkg/sub/file.stl`` (``model://`` is read the same way,
as Pinocchio does), ``file:///abs/path``, an absolute path, or a path relative to the URDF's
folder. ``package://`` names are looked up under a list of *search roots*: a root holds the
package as a sub-folder (``<root>/pkg/sub/file.stl``), or is the package folder itself (its name
is ``pkg``). The roots, in order:

1. the caller's ``package_dirs``,
2. the URDF's folder and every ancestor of it,
3. every entry of the ``ROS_PACKAGE_PATH`` environment variable,
4. example-robot-data's ``robots`` folder and the ``share`` folder that holds it.

:func:`package_search_roots` returns them in the layout Pinocchio expects for its
``package_dirs`` argument (Pinocchio only tries ``<dir>/pkg/sub``, so a package folder given by
the caller is followed by its parent).
"""

from __future__ import annotations

import functools
import importlib.util
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from urllib.parse import unquote

__all__ = ["MeshResolver", "example_robot_data_dir", "package_search_roots"]

_PACKAGE_SCHEMES = ("package://", "model://")


@functools.cache
def example_robot_data_dir() -> Path | None:
    """The ``robots`` folder of the installed example-robot-data, or None when not installed.

    The package is located with :func:`importlib.util.find_spec`, which does not import it
    (importing ``example_robot_data`` imports Pinocchio). From the package folder we walk up to
    the installation prefix that holds ``share/example-robot-data/robots``: with the pip (cmeel)
    wheels that prefix is ``site-packages/cmeel.prefix``; with conda or a system install it is
    the usual ``<prefix>`` of ``<prefix>/lib/pythonX.Y/site-packages``.

    Returns:
        The absolute path of ``.../share/example-robot-data/robots``, or None.
    """
    try:
        spec = importlib.util.find_spec("example_robot_data")
    except (ImportError, ValueError):
        return None
    if spec is None:
        return None
    if spec.submodule_search_locations:
        start = Path(next(iter(spec.submodule_search_locations)))
    elif spec.origin:
        start = Path(spec.origin).parent
    else:
        return None
    for folder in (start, *start.parents):
        robots = folder / "share" / "example-robot-data" / "robots"
        if robots.is_dir():
            return robots
    return None


def _absolute(path: str | Path) -> Path:
    return Path(os.path.abspath(os.path.expanduser(os.fspath(path))))


def _unique(paths: Iterable[Path]) -> list[Path]:
    seen: set[Path] = set()
    out = []
    for path in paths:
        if path not in seen:
            seen.add(path)
            out.append(path)
    return out


def _ros_package_path() -> list[Path]:
    value = os.environ.get("ROS_PACKAGE_PATH", "")
    return [_absolute(entry) for entry in value.split(os.pathsep) if entry.strip()]


def _ancestors(urdf_path: str | Path | None) -> list[Path]:
    if urdf_path is None:
        return []
    folder = _absolute(urdf_path).parent
    return [folder, *folder.parents]


def _example_robot_data_roots() -> list[Path]:
    robots = example_robot_data_dir()
    if robots is None:
        return []
    # robots/ holds ``ur_description``...; share/ holds ``example-robot-data``, the package
    # the example-robot-data URDFs themselves name (package://example-robot-data/robots/...).
    return [robots, robots.parent.parent]


def _search_roots(urdf_path: str | Path | None, package_dirs: Sequence[str | Path]) -> list[Path]:
    """The roots in search order, the caller's package folders as given (not their parents)."""
    return _unique(
        [
            *(_absolute(d) for d in package_dirs),
            *_ancestors(urdf_path),
            *_ros_package_path(),
            *_example_robot_data_roots(),
        ]
    )


def package_search_roots(
    urdf_path: str | Path | None, package_dirs: Sequence[str | Path] = ()
) -> list[Path]:
    """The ordered folders under which ``package://pkg/...`` names are looked up.

    The result is meant for Pinocchio's ``package_dirs`` argument. Pinocchio resolves
    ``package://pkg/sub`` to the first ``<dir>/pkg/sub`` that exists, so each of the caller's
    ``package_dirs`` is followed by its parent, in case it is the package folder itself. The
    URDF's ancestors already include the parent of any ancestor that is the package.

    Args:
        urdf_path: the URDF file (its folder and ancestors are searched), or None for a URDF
            given as a string.
        package_dirs: the caller's folders; each is a package folder or a folder of packages.

    Returns:
        Absolute folders, without duplicates, in search order.
    """
    user = []
    for d in package_dirs:
        folder = _absolute(d)
        user += [folder, folder.parent]
    return _unique([*user, *_search_roots(urdf_path, ())])


class MeshResolver:
    """Finds the file a URDF mesh filename refers to.

    Lookups are cached: a URDF with thousands of links usually reuses a few meshes, and the
    existence of each package folder under each root is tested once.

    Attributes:
        urdf_path: the URDF file, or None for a URDF given as a string.
        base_dir: the folder relative filenames are relative to (the URDF's folder, or the
            current directory when there is no file).
        roots: the search roots for ``package://`` names, in order.
    """

    def __init__(self, urdf_path: str | Path | None, package_dirs: Sequence[str | Path] = ()):
        """Prepares the search roots.

        Args:
            urdf_path: the URDF file, or None for a URDF given as a string.
            package_dirs: extra folders for ``package://`` names, searched first; each is a
                package folder (named like the package) or a folder holding packages.
        """
        self.urdf_path = _absolute(urdf_path) if urdf_path is not None else None
        self.base_dir = self.urdf_path.parent if self.urdf_path is not None else Path.cwd()
        self.roots = _search_roots(self.urdf_path, package_dirs)
        self._resolved: dict[str, Path | None] = {}
        self._packages: dict[str, list[Path]] = {}
        self._candidates_cache: dict[str, list[Path]] = {}

    def _candidates(self, package: str) -> list[Path]:
        """Every folder that could be ``package``, in search order (cached)."""
        out = self._candidates_cache.get(package)
        if out is None:
            out = []
            for root in self.roots:
                if root.name == package:
                    out.append(root)
                out.append(root / package)
            out = self._candidates_cache[package] = _unique(out)
        return list(out)

    def _package_folders(self, package: str) -> list[Path]:
        """The candidate folders of ``package`` that exist (cached)."""
        folders = self._packages.get(package)
        if folders is None:
            folders = [p for p in self._candidates(package) if p.is_dir()]
            self._packages[package] = folders
        return folders

    @staticmethod
    def _split_package(filename: str) -> tuple[str, str] | None:
        for scheme in _PACKAGE_SCHEMES:
            if filename.startswith(scheme):
                # "package:///pkg/sub" (seen in example-robot-data) means "package://pkg/sub":
                # Pinocchio's "<dir>/" + "/pkg/sub" finds it too.
                package, _, sub = filename[len(scheme) :].lstrip("/").partition("/")
                return (package, sub) if package and sub else None
        return None

    def _local_path(self, filename: str) -> Path | None:
        """The path a non-package filename names, or None for an unsupported URL scheme."""
        if filename.startswith("file://"):
            path = unquote(filename[len("file://") :])
            if path.startswith("localhost/"):
                path = path[len("localhost") :]
        elif "://" in filename:
            return None
        else:
            path = filename
        path = os.path.expanduser(path)
        return Path(path) if os.path.isabs(path) else self.base_dir / path

    def resolve(self, filename: str) -> Path | None:
        """The file ``filename`` refers to.

        Args:
            filename: a URDF ``<mesh filename>`` value.

        Returns:
            The existing file, or None when it is not found (or the URL scheme is not
            ``package``, ``model`` or ``file``).
        """
        filename = filename.strip()
        if filename in self._resolved:
            return self._resolved[filename]
        found: Path | None = None
        split = self._split_package(filename)
        if split is not None:
            package, sub = split
            for folder in self._package_folders(package):
                candidate = folder / sub
                if candidate.is_file():
                    found = candidate
                    break
        elif filename and not any(filename.startswith(s) for s in _PACKAGE_SCHEMES):
            path = self._local_path(filename)
            if path is not None and path.is_file():
                found = path
        self._resolved[filename] = found
        return found

    def search_dirs(self, filename: str) -> list[Path]:
        """The folders :meth:`resolve` looks in for ``filename``, for error messages.

        Args:
            filename: a URDF ``<mesh filename>`` value.

        Returns:
            For a ``package://pkg/...`` name, every folder tried as the package ``pkg``; for a
            path, the folder it is in. Empty for an unsupported URL.
        """
        filename = filename.strip()
        split = self._split_package(filename)
        if split is not None:
            return self._candidates(split[0])
        if any(filename.startswith(s) for s in _PACKAGE_SCHEMES):
            return list(self.roots)
        path = self._local_path(filename) if filename else None
        return [path.parent] if path is not None else []
