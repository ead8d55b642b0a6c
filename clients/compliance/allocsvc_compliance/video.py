"""``--video``: pictures of a MuJoCo run, rendered offscreen.

MuJoCo renders through OpenGL; without a display it needs EGL (or OSMesa), chosen with the
environment variable ``MUJOCO_GL`` before MuJoCo is imported — this module sets ``egl`` when it
is unset. `check_video` tries it on a one-sphere model before any run, so a machine without a
GL context gets one clear error line, never a failure after the run.

``FILE.png`` is a strip of frames every `STRIP_PERIOD_S` (two rows), written with zlib alone;
``FILE.mp4`` is a 25 fps video and needs imageio with its ffmpeg
(``pip install 'allocsvc-compliance[video]'``).
"""

from __future__ import annotations

import os
import struct
import zlib
from typing import Any

import numpy as np

STRIP_PERIOD_S = 0.25
"""Time between the frames of a PNG strip [s]."""

VIDEO_FPS = 25
"""Frames per second of an mp4 [1/s]."""

FRAME_SIZE = (320, 240)
"""Width and height of a frame [px]."""


class VideoUnavailable(RuntimeError):
    """No offscreen GL context, or no mp4 encoder, or an unknown file type."""


def _mujoco() -> Any:
    os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco

    return mujoco


def check_video(path: str) -> None:
    """Raise `VideoUnavailable` now if `path` cannot be written on this machine."""
    if not path.endswith((".png", ".mp4")):
        raise VideoUnavailable(f"--video {path}: expected a .png (strip of frames) or .mp4 file")
    if path.endswith(".mp4"):
        try:
            import imageio.v2  # noqa: F401
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise VideoUnavailable(
                "--video FILE.mp4 needs imageio and imageio-ffmpeg: pip install "
                "'allocsvc-compliance[video]' (or write a .png strip of frames)"
            ) from None
    try:
        mujoco = _mujoco()
        model = mujoco.MjModel.from_xml_string(
            '<mujoco><worldbody><geom type="sphere" size="0.1"/></worldbody></mujoco>'
        )
        renderer = mujoco.Renderer(model, 8, 8)
        renderer.close()
    except Exception as exc:  # noqa: BLE001 - any GL failure means: no offscreen rendering here
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise VideoUnavailable(
            f"--video: no offscreen OpenGL context on this machine (MUJOCO_GL="
            f"{os.environ.get('MUJOCO_GL')}): {first}"
        ) from None


def write_png(path: str, image: np.ndarray) -> None:
    """Write an (h, w, 3) uint8 image as an RGB PNG."""
    height, width, _ = image.shape
    rows = b"".join(b"\x00" + image[y].tobytes() for y in range(height))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data))
            + kind
            + data
            + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
        )

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    with open(path, "wb") as out:
        out.write(b"\x89PNG\r\n\x1a\n")
        out.write(chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows, 6)))
        out.write(chunk(b"IEND", b""))


class VideoRecorder:
    """Renders the scene at a fixed period and writes the strip or video on `close`.

    Parameters
    ----------
    model
        The compiled ``MjModel``.
    path
        ``.png`` or ``.mp4`` (see the module docstring).
    look_at
        Point the camera looks at (the load's start) [m].
    """

    def __init__(self, model: Any, path: str, look_at: np.ndarray) -> None:
        mujoco = _mujoco()
        self._mujoco = mujoco
        self.path = path
        width, height = FRAME_SIZE
        self._renderer = mujoco.Renderer(model, height, width)
        self._camera = mujoco.MjvCamera()
        self._camera.lookat[:] = look_at
        self._camera.distance = 2.2
        self._camera.azimuth = 135.0
        self._camera.elevation = -25.0
        self.period_s = STRIP_PERIOD_S if path.endswith(".png") else 1.0 / VIDEO_FPS
        self._next_s = 0.0
        self.frames: list[np.ndarray] = []

    def capture(self, data: Any, time_s: float) -> None:
        """Render a frame if one is due at `time_s` [s]."""
        if time_s + 1e-9 < self._next_s:
            return
        self._next_s += self.period_s
        self._renderer.update_scene(data, camera=self._camera)
        self.frames.append(np.array(self._renderer.render(), dtype=np.uint8))

    def close(self) -> None:
        """Write the file and release the renderer."""
        self._renderer.close()
        if not self.frames:
            return
        if self.path.endswith(".png"):
            per_row = (len(self.frames) + 1) // 2
            blank = np.zeros_like(self.frames[0])
            padded = self.frames + [blank] * (2 * per_row - len(self.frames))
            rows = [np.concatenate(padded[i : i + per_row], axis=1) for i in (0, per_row)]
            write_png(self.path, np.concatenate(rows, axis=0))
            return
        import imageio.v2 as imageio

        frames: list[Any] = list(self.frames)  # imageio types its frames list as invariant
        imageio.mimwrite(self.path, frames, fps=VIDEO_FPS)
