"""Headless rendering of a rollout's configurations: frames, snapshot strips, MP4 and GIF.

Works on a CPU-only machine with `MUJOCO_GL=egl` (Mesa's software renderer). mujoco reads
MUJOCO_GL when it is first imported, so the `mjx-infant` command sets it (`cli.default_gl`)
before anything imports mujoco; in a notebook, set it yourself before importing mujoco. The camera `track`
follows the upper body.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from mjx_infant.errors import UsageError


def require_gl() -> None:
    """Fails early, saying what to install, when rendering is off (no libEGL)."""
    import mujoco

    if not hasattr(mujoco, "GLContext"):  # mujoco defines no GL backend when MUJOCO_GL turns it off
        raise UsageError(f"rendering is off (MUJOCO_GL={os.environ.get('MUJOCO_GL')}; `mjx-infant` sets this where it "
                         "finds no libEGL): install Mesa's libegl1, or set MUJOCO_GL=osmesa (with libosmesa) or glfw "
                         "(with a display)")


def at_fps(times: np.ndarray, fps: float) -> np.ndarray:
    """Indices of the trace samples nearest to a clock ticking at `fps`."""
    picks = np.searchsorted(times, np.arange(times[0], times[-1] + 1e-9, 1.0 / fps))
    return np.minimum(picks, len(times) - 1)


def frames(model, qpos: np.ndarray, times: np.ndarray, picks: np.ndarray, height: int = 360, width: int = 480,
           camera: str = "track", clock: bool = True) -> list[np.ndarray]:
    """RGB frames of the samples `picks` of a (T, nq) configuration trace sampled at `times`."""
    import mujoco
    from PIL import Image, ImageDraw

    require_gl()
    data = mujoco.MjData(model)
    out = []
    with mujoco.Renderer(model, height, width) as renderer:
        for i in picks:
            data.qpos[:] = qpos[i]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=camera)
            img = renderer.render()
            if clock:
                im = Image.fromarray(img)
                ImageDraw.Draw(im).text((10, 8), f"t = {times[i]:5.2f} s", fill=(20, 20, 20))
                img = np.asarray(im)
            out.append(img)
    return out


def strip(model, qpos: np.ndarray, times: np.ndarray, count: int = 6, height: int = 240, width: int = 320) -> np.ndarray:
    """`count` snapshots evenly spaced over the trace, side by side (the paper's Figs. 10-11)."""
    picks = np.linspace(0, len(times) - 1, count).round().astype(int)
    return np.concatenate(frames(model, qpos, times, picks, height, width), axis=1)


def write_video(path: str | Path, images: list[np.ndarray], fps: float) -> None:
    """MP4 (H.264 through imageio-ffmpeg's bundled ffmpeg) or GIF, by the file's suffix."""
    import imageio.v3 as iio

    path = Path(path)
    if path.suffix == ".gif":
        iio.imwrite(path, np.stack(images), duration=1000.0 / fps, loop=0)
    elif path.suffix == ".mp4":
        _mp4(path, images, fps)
    else:
        raise ValueError(f"{path}: the video must end in .mp4 or .gif")


def _mp4(path: Path, images: list[np.ndarray], fps: float) -> None:
    import imageio_ffmpeg

    h, w = images[0].shape[:2]
    writer = imageio_ffmpeg.write_frames(str(path), (w, h), fps=fps, codec="libx264", pix_fmt_out="yuv420p",
                                         macro_block_size=8)
    writer.send(None)
    for img in images:
        writer.send(np.ascontiguousarray(img))
    writer.close()
