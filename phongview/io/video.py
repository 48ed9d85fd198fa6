"""Clips: a sequence of (H, W, 4) uint8 frames to an animated GIF or WebP (Pillow), an MP4
(H.264 through PyAV, the ``[video]`` extra) or numbered image files.

Every writer is atomic: ``finish`` puts the complete clip in place, ``abort`` (or an exception
inside ``with``) leaves nothing behind, not even the frames already written.
"""

from __future__ import annotations

import logging
import os
import re
import shutil
import tempfile
import threading
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

import numpy as np

from phongview.errors import PhongviewError
from phongview.io.atomic import write_atomic, write_atomic_with
from phongview.io.output import (
    PNG_COMPRESS_LEVEL,
    channels_to_write,
    image_format,
    write_image,
)

if TYPE_CHECKING:  # concurrent.futures is imported by the frame writer, when it starts
    from concurrent.futures import Future, ThreadPoolExecutor

log = logging.getLogger("phongview")

#: Frames per second a clip may have: more is a mistake (a --duration of seconds at it is
#: already thousands of frames), and GIF counts its delays in hundredths of a second.
MAX_FPS = 240.0
#: Frames a clip may have: 9 hours at 30 fps. More is a mistake (a --duration in the wrong
#: unit), and the camera list alone would fill memory.
MAX_FRAMES = 1_000_000
#: Memory a .gif or .webp may hold in frames before it is written (they encode at the end).
MAX_BUFFERED_BYTES = 4 << 30
#: Frames sampled (evenly) to build a GIF's one palette for the whole clip.
PALETTE_SAMPLES = 16
#: Threads that encode numbered frames at once (each frame is a file of its own).
FRAME_THREADS = min(4, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                    else os.cpu_count() or 1)
_FRAME_NUMBER = re.compile(r"%0?\d*d")


def frame_durations(count: int, fps: float, tick_ms: int) -> list[int]:
    """Milliseconds each frame shows, in whole ``tick_ms`` (GIF counts hundredths of a
    second): the frames keep to their times k / fps, so 30 fps plays 30, 40, 30, ... ms and
    not 30 ms each, 10% fast."""
    ticks = [round(k * 1000.0 / fps / tick_ms) for k in range(count + 1)]
    return [max(1, b - a) * tick_ms for a, b in zip(ticks, ticks[1:], strict=False)]


class ClipWriter:
    """Frames in, one clip out. Use as a context manager, or call ``finish``/``abort``."""

    def __init__(self, path: Path, fps: float) -> None:
        self.path, self.fps, self.count = Path(path), float(fps), 0

    def add(self, rgba: np.ndarray) -> None:
        raise NotImplementedError

    def finish(self) -> None:
        raise NotImplementedError

    def abort(self) -> None:
        """Leave nothing behind."""

    def __enter__(self) -> ClipWriter:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if kind is None:
            self.finish()
        else:
            self.abort()


class _Buffered(ClipWriter):
    """GIF and WebP: Pillow writes them whole, so frames are kept until ``finish``."""

    def __init__(self, path: Path, fps: float, dither: bool = False) -> None:
        super().__init__(path, fps)
        self.frames: list[np.ndarray] = []
        self.dither = dither

    def add(self, rgba: np.ndarray) -> None:
        self.frames.append(np.ascontiguousarray(rgba[..., :3]))
        self.count += 1

    def abort(self) -> None:
        self.frames.clear()

    def finish(self) -> None:
        if not self.frames:
            raise PhongviewError(f"{self.path.name}: a clip needs at least one frame")
        images = self._images()
        fmt, options = self._format()
        durations = frame_durations(len(images), self.fps, 10 if fmt == "GIF" else 1)
        write_atomic_with(self.path, lambda f: images[0].save(
            f, format=fmt, save_all=True, append_images=images[1:], duration=durations,
            loop=0, **options))
        self.frames.clear()

    def _images(self) -> list[Any]:
        from PIL import Image

        return [Image.fromarray(frame, "RGB") for frame in self.frames]

    def _format(self) -> tuple[str, dict[str, Any]]:
        # Lossless; method 0 (the fastest: 30 ms a 512x512 frame, method 4 took 300) and
        # quality 0 (least effort; lossless keeps every pixel whatever it is).
        return "WEBP", {"lossless": True, "quality": 0, "method": 0}


class _Gif(_Buffered):
    """One adaptive palette for the whole clip (built from frames spread over it), so colours
    do not flicker between frames; Floyd-Steinberg dithering on request."""

    def _images(self) -> list[Any]:
        from PIL import Image

        step = max(1, len(self.frames) // PALETTE_SAMPLES)
        sample = np.concatenate(self.frames[::step], axis=0)
        palette = Image.fromarray(sample, "RGB").quantize(
            colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
        dither = Image.Dither.FLOYDSTEINBERG if self.dither else Image.Dither.NONE
        return [Image.fromarray(frame, "RGB").quantize(palette=palette, dither=dither)
                for frame in self.frames]

    def _format(self) -> tuple[str, dict[str, Any]]:
        return "GIF", {"optimize": False, "disposal": 1}


class _Mp4(ClipWriter):
    """H.264 in yuv420p, streamed to a temporary file beside the output. yuv420p needs even
    sizes: an odd last row or column is repeated."""

    def __init__(self, path: Path, fps: float) -> None:
        super().__init__(path, fps)
        try:
            import av
        except ImportError:
            raise PhongviewError("writing .mp4 needs PyAV: pip install 'phongview[video]'") \
                from None
        directory = self.path.parent if str(self.path.parent) else Path(".")
        if not directory.is_dir():
            raise PhongviewError(f"output directory does not exist: {directory}")
        try:
            fd, self.tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".mp4",
                                            dir=directory)
        except OSError as exc:  # a read-only folder: named, not the hidden file's name
            raise PhongviewError(f"cannot write to {directory}: {exc.strerror}") from None
        os.close(fd)
        self.av = av
        self.container = av.open(self.tmp, mode="w", format="mp4")
        self.stream: Any = None

    def add(self, rgba: np.ndarray) -> None:
        # The RGBA frame as it is: FFmpeg converts it to yuv420p itself, and taking RGB out
        # first cost a third more (5.7 against 4.0 ms of CPU a 512x512 frame, with x264).
        h, w = rgba.shape[:2]
        if h % 2 or w % 2:
            rgba = np.pad(rgba, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")
        rgba = np.ascontiguousarray(rgba)
        if self.stream is None:
            from fractions import Fraction

            self.stream = self.container.add_stream(
                "libx264", rate=Fraction(self.fps).limit_denominator(1001))
            self.stream.width, self.stream.height = rgba.shape[1], rgba.shape[0]
            self.stream.pix_fmt = "yuv420p"
            # crf 18: visually lossless; veryfast: 3.6 against 4.4 ms a 512x512 frame
            # (medium), for about the same size, so the encoder keeps up with the renderer.
            # No inter 8x8 partitions and a 5-frame look-ahead: 3.3 against 3.9 ms of CPU a
            # frame, for a 4% larger file (174 against 168 KiB for the bench's turntable).
            self.stream.options = {"crf": "18", "preset": "veryfast",
                                   "x264-params": "partitions=i8x8,i4x4:rc-lookahead=5"}
        frame = self.av.VideoFrame.from_ndarray(rgba, format="rgba")
        for packet in self.stream.encode(frame):
            self.container.mux(packet)
        self.count += 1

    def finish(self) -> None:
        try:
            if self.stream is None:
                raise PhongviewError(f"{self.path.name}: a clip needs at least one frame")
            for packet in self.stream.encode():
                self.container.mux(packet)
            self.container.close()
            os.chmod(self.tmp, 0o644)
            os.replace(self.tmp, self.path)
        except BaseException:
            self.abort()
            raise

    def abort(self) -> None:
        try:
            self.container.close()
        except Exception:  # closing a half-written container may fail: the file goes anyway
            pass
        Path(self.tmp).unlink(missing_ok=True)


class _Numbered(ClipWriter):
    """``frames/%04d.png``: one image a frame (any image extension). The frames are written
    into a hidden folder of their own and moved into place by ``finish``: the whole folder
    at once where it is new, frame by frame where it is there already. ``abort`` removes the
    hidden folder, so an earlier clip's frames of the same names are kept as they were.

    Frames are independent, so they are encoded on up to ``FRAME_THREADS`` threads of this
    writer's own, started by the thread that adds (and so at its priority: see
    ``gl.clips``); ``add`` waits only while that many frames are already in hand. One thread
    left a core idle whenever the renderer waited for it: 1.28 against 1.20x the render-only
    loop with two, medians of nine interleaved rounds of the bench's turntable."""

    def __init__(self, path: Path, fps: float, color_space: str = "srgb",
                 transparent: bool = False) -> None:
        super().__init__(path, fps)
        self.transparent = transparent
        if len(_FRAME_NUMBER.findall(self.path.name)) != 1 or "%" in self.path.parent.name:
            raise PhongviewError(f"{path}: a frame pattern has one frame number, in the file "
                                 "name, such as frames/%04d.png")
        fmt, _ = image_format(Path(str(path) % 0))  # an unknown extension fails before any frame
        self.folder = self.path.parent if str(self.path.parent) else Path(".")
        above = self.folder.parent
        if self.folder.exists() and not self.folder.is_dir():
            raise PhongviewError(f"{self.folder} is a file: the frames need a folder there")
        if not self.folder.is_dir() and not above.is_dir():  # the frames' own folder, no more
            raise PhongviewError(f"output directory does not exist: {above}")
        # New folder: staged beside it and renamed into place; else staged inside it.
        stage_in = self.folder if self.folder.is_dir() else above
        try:
            self.stage = Path(tempfile.mkdtemp(prefix=f".{self.folder.name}.frames.",
                                               dir=stage_in))
        except OSError as exc:
            raise PhongviewError(f"cannot write to {stage_in}: {exc.strerror}") from None
        self.written: list[Path] = []  # staged frames
        self.color_space = color_space
        self.png = fmt == "PNG" and _FfmpegPng.available()
        self.local = threading.local()  # each thread's own FFmpeg PNG encoder
        self.pool: ThreadPoolExecutor | None = None
        self.pending: list[Future[None]] = []
        self.closed = False

    def add(self, rgba: np.ndarray) -> None:
        if self.closed:
            raise PhongviewError(f"{self.path}: the clip is already finished or abandoned")
        out = self.stage / (self.path.name % self.count)
        self.count += 1
        self.written.append(out)
        from concurrent import futures

        if self.pool is None:
            self.pool = futures.ThreadPoolExecutor(FRAME_THREADS,
                                                   thread_name_prefix="phongview-frame")
        self.pending.append(self.pool.submit(self._write, out, rgba.copy()))  # kept: a copy
        if len(self.pending) >= FRAME_THREADS:  # bound the frames in hand; raise a failure
            done, _ = futures.wait(self.pending, return_when=futures.FIRST_COMPLETED)
            self.pending = [f for f in self.pending if f not in done]
            for future in done:
                future.result()

    def _write(self, out: Path, rgba: np.ndarray) -> None:
        if self.png:
            if getattr(self.local, "png", None) is None:
                self.local.png = _FfmpegPng(self.color_space, self.transparent)
            write_atomic(out, self.local.png.encode(rgba))
        else:
            write_image(out, rgba, self.color_space, self.transparent)

    def _stop(self, cancel: bool) -> list[Future[None]]:
        """End the threads (``cancel``: frames not yet started are dropped); the frames that
        were in hand."""
        self.closed = True
        pending, self.pending = self.pending, []
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=cancel)
            self.pool = None
        return pending

    def finish(self) -> None:
        try:
            for future in self._stop(cancel=False):
                future.result()  # the first failure, if any
            if not self.written:
                raise PhongviewError(f"{self.path}: a clip needs at least one frame")
            self._move_into_place()
        except BaseException:
            self.abort()
            raise
        if Path(str(self.path) % self.count).exists():
            log.warning("%s: the frames from %d on are an earlier clip's", self.path,
                        self.count)

    def _move_into_place(self) -> None:
        if not self.folder.exists():
            os.chmod(self.stage, 0o755)  # mkdtemp's is 0o700
            os.rename(self.stage, self.folder)
            return
        for staged in self.written:
            os.replace(staged, self.folder / staged.name)
        self.stage.rmdir()

    def abort(self) -> None:
        """Remove the staged frames, after the threads have ended (a frame removed while a
        thread still writes it would come back). A Ctrl+C meanwhile waits for them too, and
        is raised once the frames are gone."""
        interrupted: KeyboardInterrupt | None = None
        while True:
            try:
                self._stop(cancel=True)
                break
            except KeyboardInterrupt as exc:
                interrupted = exc
        shutil.rmtree(self.stage, ignore_errors=True)
        if interrupted is not None:
            raise interrupted


class _FfmpegPng:
    """PNG frames through FFmpeg's encoder (PyAV, where the ``[video]`` extra is installed):
    5.2 ms a 512x512 RGBA frame against Pillow's 10-12 ms at the same zlib level 1 (Pillow
    tries all five row filters on every row), for files about 30% larger. It uses the Up
    filter: 3.6 against Sub's 4.1 ms, and 75 against 80 KiB, on the bench's turntable. The
    same pixels, and the same colour chunks as ``write_image``'s (sRGB and gAMA, or gAMA 1.0
    for linear), with FFmpeg's cHRM beside them. A frame of another size than the one before
    gets an encoder of its own (one would rescale it)."""

    def __init__(self, color_space: str, transparent: bool = False) -> None:
        import av

        self.av = av
        self.transparent = transparent  # RGBA frames; else RGB
        self.ctx: Any = None  # the codec context, made at the first frame of each size
        # ITU-T H.273 code points: transfer 13 is sRGB, 8 linear; primaries 1 are BT.709/sRGB.
        self.trc = 13 if color_space == "srgb" else 8

    @staticmethod
    def available() -> bool:
        """PyAV imports (a broken install falls back to Pillow, as a missing one does)."""
        try:
            import av  # noqa: F401
        except ImportError:
            return False
        return True

    def encode(self, rgba: np.ndarray) -> bytes:
        image = channels_to_write(rgba, self.transparent)  # RGBA for transparent, as stills
        h, w = image.shape[:2]
        pix_fmt = "rgba" if image.shape[2] == 4 else "rgb24"
        if self.ctx is None or (self.ctx.width, self.ctx.height, self.ctx.pix_fmt) != (
                w, h, pix_fmt):
            from fractions import Fraction

            self.ctx = self.av.CodecContext.create("png", "w")
            self.ctx.width, self.ctx.height, self.ctx.pix_fmt = w, h, pix_fmt
            self.ctx.sample_aspect_ratio = Fraction(1, 1)  # square pixels (pHYs 1:1)
            self.ctx.color_trc, self.ctx.color_primaries = self.trc, 1
            self.ctx.options = {"pred": "up", "compression_level": str(PNG_COMPRESS_LEVEL)}
        frame = self.av.VideoFrame.from_ndarray(image, format=pix_fmt)
        frame.color_trc, frame.color_primaries = self.trc, 1
        return b"".join(bytes(packet) for packet in self.ctx.encode(frame))


def fps_expected() -> str:
    return f"expected frames per second above 0 and at most {MAX_FPS:g}"


def check_frames(frames: Any) -> int:
    """``frames`` as a count a clip may have (1 to ``MAX_FRAMES``), or one line."""
    if isinstance(frames, bool) or not isinstance(frames, int | np.integer):
        raise PhongviewError(f"frames: expected a whole number, got {frames!r}")
    if not 1 <= frames <= MAX_FRAMES:
        raise PhongviewError(f"a clip has 1 to {MAX_FRAMES:,} frames, got {frames:,}")
    return int(frames)


def check_buffered(path: Path, frames: int, width: int, height: int) -> None:
    """A .gif or .webp holds every frame in memory until it is written: refuse, before any
    work, a clip whose frames would take more than ``MAX_BUFFERED_BYTES``."""
    need = frames * width * height * 4
    if Path(path).suffix.lower() in (".gif", ".webp") and need > MAX_BUFFERED_BYTES:
        raise PhongviewError(f"{Path(path).name}: {frames:,} frames of {width}x{height} would "
                             f"hold {need / 2**30:.1f} GiB in memory until the clip is "
                             f"written; write an .mp4 or numbered frames, or fewer frames")


def check_fps(fps: float) -> float:
    """``fps``, or one line naming the range."""
    if not 0 < fps <= MAX_FPS:
        raise PhongviewError(f"fps: {fps_expected()}, got {fps:g}")
    return fps


def is_clip_only(path: str | Path) -> bool:
    """Whether ``path`` can only hold a clip: a .gif, an .mp4 or a numbered frame pattern.
    A .webp is a still image unless frames are asked for (``--turntable``, ``--path``)."""
    return Path(path).suffix.lower() in (".gif", ".mp4") or bool(
        _FRAME_NUMBER.search(str(path)))


def open_clip(path: str | Path, fps: float = 30.0, dither: bool = False,
              color_space: str = "srgb", transparent: bool = False) -> ClipWriter:
    """The writer for ``path``: .gif, .webp, .mp4, or a pattern with a frame number such
    as ``frames/%04d.png`` (whose files say ``color_space``, RGBA where ``transparent``).
    One line for anything else."""
    check_fps(fps)
    path = Path(path)
    if _FRAME_NUMBER.search(str(path)):
        return _Numbered(path, fps, color_space, transparent)
    suffix = path.suffix.lower()
    if suffix == ".gif":
        return _Gif(path, fps, dither)
    if suffix == ".webp":
        return _Buffered(path, fps)
    if suffix == ".mp4":
        return _Mp4(path, fps)
    raise PhongviewError(f"cannot write a clip to {path.name}: expected .gif, .webp, .mp4 or "
                         "a numbered pattern such as frames/%04d.png")
