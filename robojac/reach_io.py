"""A reachability map's files: ``reach.npz`` (arrays), ``reach.json`` (summary), ``reach.h5``
(Reuleaux's layout) and PNG plots; reading a map back; and the checkpoint of a run in progress
(``chunks/chunk_NNNNNN.npz`` as they finish, ``reach.args.json`` the arguments that define the
map, so that a run started again resumes and one with other arguments is refused).

``reach.h5`` follows Reuleaux's ``map_creator`` (ros-industrial-attic/reuleaux,
``map_creator/src/hdf5_dataset.cpp``: ``saveReachMapsToDataset``, ``saveCapMapsToDataset``,
``h5ToVectorCap``), so its ``load_reachability_map``, ``load_capability_map`` and inverse-map
tools open it (each opens only its own groups, so one file holds all three):

* ``/Spheres/sphere_dataset``: (S, 4) float64 rows ``x, y, z, D`` for every voxel with
  ``D > 0``, with a float32 attribute ``Resolution`` [m];
* ``/Poses/poses_dataset``: (P, 10) float32 rows ``cx, cy, cz, x, y, z, qx, qy, qz, qw`` for
  every reachable pose: its voxel's centre, then its position and orientation quaternion (as
  ``geometry_msgs/Pose``: vector part first). Here a pose's position is its voxel's centre.
"""

from __future__ import annotations

import io
import json
import os
from pathlib import Path

import numpy as np

from robojac._ties import first_min_index
from robojac.exceptions import InvalidArgument
from robojac.reach import ReachabilityMap, ReachError
from robojac.reach_cones import rotation_x_to


def _quaternions_xyzw(R: np.ndarray) -> np.ndarray:
    """(K, 4) unit quaternions (x, y, z, w) of rotation matrices (K, 3, 3)."""
    import pinocchio as pin

    out = np.empty((len(R), 4))
    for k, Rk in enumerate(R):
        c = pin.Quaternion(Rk).coeffs()  # x, y, z, w
        out[k] = c if c[3] >= 0 else -c
    return out + 0.0  # no -0.0


CONE, SPHERE = 1.0, 2.0  # Reuleaux's capShape identifiers


def capability_rows(m: ReachabilityMap) -> np.ndarray | None:
    """``/Capability/capability_dataset``'s (S, 10) rows (module docstring); None for a planar
    or position map."""
    if m.kind != "pose":
        return None
    cones = m.capability_cones()
    keep = np.flatnonzero(m.index > 0)
    full = cones.angle[keep] >= np.pi
    quat = _quaternions_xyzw(rotation_x_to(cones.axis[keep]))
    quat[full] = (0.0, 0.0, 0.0, 1.0)
    return np.column_stack(
        [
            np.where(full, SPHERE, CONE),
            m.index[keep],
            np.where(full, 0.0, np.degrees(cones.angle[keep])),
            m.centers[keep],
            quat,
        ]
    ).astype(np.float64)


def h5_bytes(m: ReachabilityMap) -> bytes:
    """``reach.h5`` as bytes (built in memory, so a failure writes nothing)."""
    import h5py

    keep = m.index > 0
    spheres = np.column_stack([m.centers[keep], m.index[keep]]).astype(np.float64)
    v, k = np.nonzero(m.reachable)
    quat = _quaternions_xyzw(m.rotations)
    poses = np.column_stack([m.centers[v], m.centers[v], quat[k]]).astype(np.float32)
    buf = io.BytesIO()
    with h5py.File(buf, "w") as f:
        ds = f.create_group("Spheres").create_dataset("sphere_dataset", data=spheres.reshape(-1, 4))
        ds.attrs.create("Resolution", np.array([m.resolution], dtype=np.float32))
        f.create_group("Poses").create_dataset(
            "poses_dataset", data=poses.reshape(-1, 10), maxshape=(None, 10),
            chunks=(max(1, min(len(poses), 65536)), 10),
        )  # fmt: skip
        cap = capability_rows(m)
        if cap is not None:
            ds = f.create_group("Capability").create_dataset(
                "capability_dataset", data=cap.reshape(-1, 10)
            )
            ds.attrs.create("Resolution", np.array([m.resolution], dtype=np.float32))
    return buf.getvalue()


def _layer(centers: np.ndarray, axis: int, value: float, resolution: float) -> np.ndarray:
    """The voxels of the grid layer nearest ``value`` along ``axis``."""
    vals = np.unique(np.round(centers[:, axis] / resolution).astype(int))
    if not len(vals):
        return np.zeros(len(centers), dtype=bool)
    nearest = vals[first_min_index(np.abs(vals * resolution - value))]  # midway: the lower
    return np.round(centers[:, axis] / resolution).astype(int) == nearest


def plot_slices(m: ReachabilityMap, *, dpi: int = 110) -> bytes:
    """Slices through the base coloured by D (PNG): the horizontal layer at the base's height
    and the vertical layers x = base x and y = base y (one panel for a planar map)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res = m.resolution
    if m.kind == "planar":
        panels = [("x", "y", 0, 1, np.ones(len(m.centers), dtype=bool), "plane")]
    else:
        b = m.base
        panels = [
            ("x", "y", 0, 1, _layer(m.centers, 2, b[2], res), f"z = {b[2]:.3g} m"),
            ("x", "z", 0, 2, _layer(m.centers, 1, b[1], res), f"y = {b[1]:.3g} m"),
            ("y", "z", 1, 2, _layer(m.centers, 0, b[0], res), f"x = {b[0]:.3g} m"),
        ]
    fig, axs = plt.subplots(
        1, len(panels), figsize=(4.6 * len(panels), 4.4), dpi=dpi, squeeze=False,
        layout="constrained",
    )  # fmt: skip
    sc = None
    for ax, (xl, yl, i, j, sel, title) in zip(axs[0], panels):
        c = m.centers[sel]
        d = m.index[sel]
        ax.add_patch(plt.Circle((m.base[i], m.base[j]), m.radius, fill=False, ls=":", color="0.6"))
        size = (72.0 * res / (2 * m.radius + res) * 3.6) ** 2
        sc = ax.scatter(c[:, i], c[:, j], c=d, cmap="viridis", vmin=0, vmax=100, s=size, marker="s")
        ax.set_xlabel(f"{xl} [m]")
        ax.set_ylabel(f"{yl} [m]")
        ax.set_title(f"{m.robot} {m.frame}: {title}", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlim(m.base[i] - m.radius - res, m.base[i] + m.radius + res)
        ax.set_ylim(m.base[j] - m.radius - res, m.base[j] + m.radius + res)
    if sc is not None:
        fig.colorbar(sc, ax=axs[0].tolist(), label="reachability index D [%]", shrink=0.85)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def plot_index_histogram(m: ReachabilityMap, *, dpi: int = 110) -> bytes:
    """The distribution of D over the voxels that reach at least one pose (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.6), dpi=dpi)
    d = m.index[m.index > 0]
    ax.hist(d, bins=np.linspace(0, 100, 26), color="#3b7dd8")
    ax.set_xlabel("reachability index D [%]")
    ax.set_ylabel("voxels")
    ax.set_title(
        f"{m.robot} {m.frame}: {len(d)} of {m.voxels} voxels reach a pose "
        f"({m.resolution:g} m, K = {m.rotations.shape[0]})",
        fontsize=9,
    )
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def write_reach(m: ReachabilityMap, out_dir: str | os.PathLike) -> dict[str, Path]:
    """Write ``reach.npz``, ``reach.json``, ``reach.h5``, ``reach_slices.png`` and
    ``reach_index.png`` into ``out_dir`` (created), each atomically, all rendered first.

    Returns:
        ``{kind: path}``.
    """
    from robojac._io import atomic_write_bytes, atomic_write_text, dumps_json

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    np.savez_compressed(buf, **m.arrays())
    meta = {**m.to_dict(), "dof_names": list(m.dof_names)}
    payload = {
        "npz": (out / "reach.npz", buf.getvalue()),
        "json": (out / "reach.json", dumps_json(meta) + "\n"),
        "h5": (out / "reach.h5", h5_bytes(m)),
        "slices": (out / "reach_slices.png", plot_slices(m)),
        "histogram": (out / "reach_index.png", plot_index_histogram(m)),
    }
    for path, data in payload.values():
        if isinstance(data, str):
            atomic_write_text(path, data)
        else:
            atomic_write_bytes(path, data)
    return {kind: path for kind, (path, _) in payload.items()}


def read_reach(out_dir: str | os.PathLike) -> ReachabilityMap:
    """Read a map written by :func:`write_reach`.

    Raises:
        InvalidArgument: the folder has no ``reach.npz`` / ``reach.json`` or they are broken.
    """
    d = Path(out_dir)
    npz, js = d / "reach.npz", d / "reach.json"
    if not npz.is_file() or not js.is_file():
        raise InvalidArgument(f"{d}: no reachability map (reach.npz and reach.json) there")
    try:
        meta = json.loads(js.read_text(encoding="utf-8"))
        with np.load(npz) as z:
            a = {k: z[k] for k in z.files}
    except (OSError, ValueError, KeyError) as exc:
        raise InvalidArgument(f"{d}: cannot read the map: {exc}") from None
    budget_keys = ("restarts", "max_iterations", "seed", "position_tolerance")
    budget_keys += ("orientation_tolerance", "method", "kinematics", "chunk_poses")
    try:
        m = ReachabilityMap(
            robot=meta["robot"],
            frame=meta["frame"],
            axes=tuple(meta["axes"]),
            kind=meta["kind"],
            resolution=float(meta["resolution"]),
            orientations=int(meta["orientations"]),
            rolls=int(meta["rolls"]),
            base=a["base"],
            radius=float(meta["radius"]),
            centers=a["centers"],
            rotations=a["rotations"],
            reachable=a["reachable"],
            q=a["q"],
            index=a["index"],
            manipulability=a["manipulability"],
            manipulability_mean=a["manipulability_mean"],
            dof_names=tuple(meta.get("dof_names", ())),
            budget={k: meta.get(k) for k in budget_keys},
            seconds=float(meta.get("seconds", 0.0)),
            workers=int(meta.get("workers", 1)),
            chunks=int(meta.get("chunks", 1)),
            chunks_resumed=int(meta.get("chunks_resumed", 0)),
        )
    except KeyError as exc:
        raise InvalidArgument(f"{d}: the map lacks {exc}") from None
    if all(k in a for k in ("cone_axis", "cone_angle", "cone_error")):
        # the cones as written (fitted from these rows); a map from before them is fitted anew
        m.__dict__["_cones_fitted"] = (a["cone_axis"], a["cone_angle"], a["cone_error"])
    return m


# --------------------------------------------------------------------------------------------
# Checkpoints: finished chunks in DIR/chunks, the map-defining arguments in DIR/reach.args.json

_ARGS_FILE = "reach.args.json"
_OUTPUTS = ("reach.npz", "reach.json", "reach.h5", "reach_slices.png", "reach_index.png")


class Checkpoint:
    """A map's folder: finished chunks in ``chunks/`` and the arguments that define the map
    in ``reach.args.json``; refuses a folder holding another map unless ``overwrite``."""

    def __init__(self, out_dir: str | os.PathLike, key: dict, overwrite: bool) -> None:
        self.dir = Path(out_dir)
        self.chunks = self.dir / "chunks"
        self.key = key
        args_path = self.dir / _ARGS_FILE
        if self.dir.exists() and not self.dir.is_dir():
            raise ReachError(f"{self.dir}: exists and is not a folder")
        old = None
        if args_path.is_file():
            try:
                old = json.loads(args_path.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                old = {"unreadable": True}
        elif any((self.dir / name).exists() for name in _OUTPUTS) and not overwrite:
            raise ReachError(
                f"{self.dir} holds reach files robojac did not record arguments for: "
                "choose another folder or pass --overwrite"
            )
        if old is not None and old != key and not overwrite:
            diff = sorted(k for k in set(old) | set(key) if old.get(k) != key.get(k))
            raise ReachError(
                f"{self.dir} holds a map made with different arguments "
                f"({', '.join(diff)}): choose another folder or pass --overwrite"
            )
        if overwrite and (old != key or old is None):
            self._clear()
        from robojac._io import atomic_write_text, dumps_json

        self.chunks.mkdir(parents=True, exist_ok=True)
        atomic_write_text(args_path, dumps_json(key) + "\n")

    def _clear(self) -> None:
        if self.chunks.is_dir():
            for p in self.chunks.glob("chunk_*.npz"):
                p.unlink()
        for name in _OUTPUTS:
            p = self.dir / name
            if p.is_file():
                p.unlink()

    def path(self, i: int) -> Path:
        return self.chunks / f"chunk_{i:06d}.npz"

    def load(self, i: int, lo: int, hi: int) -> dict | None:
        p = self.path(i)
        if not p.is_file():
            return None
        try:
            with np.load(p) as z:
                out = {"reachable": z["reachable"]}
                known = ("q_hit", "manip_hit", "q", "manipulability")
                known += ("cone_axis", "cone_angle", "cone_error")
                out |= {k: z[k] for k in known if k in z}
                if not (("q_hit" in out and "manip_hit" in out) or "q" in out):
                    return None  # not a chunk robojac wrote: solve it again
                if int(z["lo"]) != lo or int(z["hi"]) != hi:
                    return None
        except (OSError, ValueError, KeyError, EOFError):
            return None  # a torn file: solve the chunk again
        return {"lo": lo, "hi": hi, **out}

    def save(self, i: int, result: dict) -> None:
        from robojac._io import atomic_write_bytes

        buf = io.BytesIO()
        np.savez(buf, **result)
        atomic_write_bytes(self.path(i), buf.getvalue())
