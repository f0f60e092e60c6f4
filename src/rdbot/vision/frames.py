"""Camera frames as bytes (JPEG or PNG): checked against the limits, then decoded to a grey image.

The header is read first (Pillow reads only that when opening), so an image too large a side is
refused before any pixel is decompressed; a truncated file is refused rather than padded grey.
"""

from __future__ import annotations

import io
import warnings

import numpy as np

MAX_BYTES = 5 * 1024 * 1024
MAX_SIDE_PX = 4096
KINDS = {"image/jpeg": "JPEG", "image/png": "PNG"}
_MAGIC = {"JPEG": b"\xff\xd8\xff", "PNG": b"\x89PNG\r\n\x1a\n"}


class FrameError(ValueError):
    """A frame refused: `status` is the HTTP status that says why (400, 413, 415), `msg` a sentence."""

    def __init__(self, status: int, msg: str) -> None:
        super().__init__(msg)
        self.status, self.msg = status, msg


def media_kind(content_type: str | None) -> str:
    """The image format a Content-Type names ("JPEG" or "PNG"); FrameError 415 for any other."""
    kind = (content_type or "").split(";")[0].strip().lower()
    if kind not in KINDS:
        raise FrameError(415, f"send the frame as image/jpeg or image/png, not {kind or 'no Content-Type'}")
    return KINDS[kind]


def decode_frame(body: bytes, kind: str) -> np.ndarray:
    """The grey image (uint8, rows × columns) of a JPEG or PNG `body`; FrameError saying what is wrong."""
    if not body:
        raise FrameError(400, f"the body is empty: send one {kind} frame")
    if len(body) > MAX_BYTES:
        raise FrameError(413, f"the frame is {len(body) / 2**20:.1f} MB: at most {MAX_BYTES // 2**20} MB")
    if not body.startswith(_MAGIC[kind]):
        raise FrameError(400, f"the body is not a {kind} image (it does not start as one)")
    from PIL import Image  # on the first frame: a brain no phone sends frames to never loads it

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            image = Image.open(io.BytesIO(body), formats=[kind])
            width, height = image.size
            if max(width, height) > MAX_SIDE_PX:
                raise FrameError(413, f"the frame is {width}×{height} pixels: at most {MAX_SIDE_PX} a side "
                                 "(the phone page sends 640 wide)")
            grey = np.asarray(image.convert("L"))
    except FrameError:
        raise
    except (OSError, SyntaxError, ValueError, Image.DecompressionBombWarning) as exc:
        raise FrameError(400, f"the {kind} frame cannot be decoded (truncated or damaged: {exc})") from exc
    return grey


def encode_frame(image: np.ndarray, kind: str = "JPEG", quality: int = 85) -> bytes:
    """A grey or BGR image as JPEG or PNG bytes (what the phone page and `rdbot camera` send)."""
    from PIL import Image

    rgb = image if image.ndim == 2 else image[:, :, ::-1]
    out = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb)).save(out, format=kind, quality=quality)
    return out.getvalue()
