"""The one policy for every path the tools read or write (docs/cli.md, "Robustness").

**Outputs** (`check_outputs`): every file ``gi-render``, ``gi-check`` and ``gi-figures`` write is
checked, all together, before any work starts:

* its extension matches what is written (`OUTPUT_EXTENSIONS`: an image format for ``-f``, ``.npz``
  for ``--checkpoint``, ``.xml`` for ``--export-mitsuba``, ``.png`` for ``--report``, ``.json``
  for ``--json``);
* it names no input of the same run and no other output of it;
* its folder exists and is writable, and it is not itself a folder (figure folders: the
  opposite, a folder or nothing);
* an existing file of another kind (by its first bytes, `sniff`) is never overwritten: a PNG is
  not replaced by a checkpoint, a checkpoint not by an image, a text file not by a report.

**Inputs** (`check_input`, `read_input`): every file is checked to be a regular file (not a
folder, a device such as ``/dev/zero``, a FIFO or a socket; symlinks are followed) of at most
`INPUT_LIMITS` bytes for its kind before it is parsed, and read with that byte limit. The limits
leave room for real inputs (a 2M-triangle binary STL is 100 MB, an 8K float EXR 400 MB).

**Any path** ``os.fsencode`` accepts works: Python opens them as they are; OpenImageIO only takes
UTF-8 strings, so `oiio_readable` and `oiio_writable` hand it a temporary ASCII name instead of
a path it cannot encode.

Only the standard library here (the CLIs check paths before NumPy loads).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import stat
import tempfile

from .errors import SceneError

_IMAGE = (".png", ".jpg", ".jpeg", ".bmp", ".exr", ".hdr", ".tif", ".tiff")  # = output.LDR/HDR_FORMATS

#: What each kind of output must be called.
OUTPUT_EXTENSIONS: dict[str, tuple[str, ...]] = {
    "image": _IMAGE,
    "checkpoint": (".npz",),
    "xml": (".xml",),
    "png": (".png",),
    "json": (".json",),
}

#: Byte limits of the inputs, by kind.
INPUT_LIMITS: dict[str, int] = {
    "scene": 2 << 30,  # COLLADA text: a 2M-triangle mesh is about 150 MB
    "mesh": 4 << 30,  # OBJ/PLY/STL/GLB: a 2M-triangle ASCII PLY is about 200 MB
    "camera": 1 << 20,  # CS184 writes 25 numbers
    "image": 8 << 30,  # 2^28 float RGBA pixels (images.MAX_PIXELS) uncompressed, 16K x 16K
    "checkpoint": 64 << 30,  # a 65536^2 film would be larger: -r limits a checkpoint first
}

_MAGIC = (  # (first bytes, kind): what an existing file holds
    (b"\x89PNG", "image"),
    (b"v/1\x01", "image"),  # OpenEXR
    (b"#?RADIANCE", "image"),
    (b"#?RGBE", "image"),
    (b"II*\x00", "image"),
    (b"MM\x00*", "image"),
    (b"\xff\xd8\xff", "image"),
    (b"BM", "image"),
    (b"PK\x03\x04", "checkpoint"),  # an .npz is a zip archive
    (b"PK\x05\x06", "checkpoint"),
)
_KIND_NAMES = {
    "image": "an image",
    "checkpoint": "a checkpoint (.npz)",
    "xml": "an XML file",
    "png": "an image",
    "json": "a JSON file",
}


class PathError(SceneError):
    """An input or output path the policy refuses (one line naming the path and the flag)."""


def shown(path) -> str:
    """A path as printed in messages (undecodable bytes escaped, so the line stays one line)."""
    return os.fsencode(path).decode("utf-8", "backslashreplace")


# --------------------------------------------------------------------------------------------
# inputs


def check_input(path, what: str, kind: str, missing: str | None = None) -> str:
    """`path` as a str, if it is a regular file of at most ``INPUT_LIMITS[kind]`` bytes;
    otherwise `PathError` naming it as `what` ("scene file", "camera settings file", ...);
    `missing` replaces `what` in "no such ..." (default `what`)."""
    p = os.fsdecode(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise PathError(f"{shown(p)}: no such {missing or what}") from None
    except OSError as e:
        raise PathError(f"{shown(p)}: cannot read the {what} ({e.strerror or type(e).__name__})") from None
    if stat.S_ISDIR(st.st_mode):
        raise PathError(f"{shown(p)}: is a directory, not {_a(what)}")
    if not stat.S_ISREG(st.st_mode):
        raise PathError(f"{shown(p)}: is not a regular file (a device, FIFO or socket), not {_a(what)}")
    limit = INPUT_LIMITS[kind]
    if st.st_size > limit:
        raise PathError(
            f"{shown(p)}: the {what} is over {_size(limit)} ({st.st_size} bytes), the most accepted"
        )
    return p


def read_input(path, what: str, kind: str, missing: str | None = None) -> bytes:
    """The bytes of a checked input (`check_input`), read with its byte limit."""
    p = check_input(path, what, kind, missing)
    limit = INPUT_LIMITS[kind]
    try:
        with open(p, "rb") as fh:
            data = fh.read(limit + 1)
    except OSError as e:
        raise PathError(f"{shown(p)}: cannot read the {what} ({e.strerror or type(e).__name__})") from None
    if len(data) > limit:  # it grew after the check
        raise PathError(f"{shown(p)}: the {what} is over {_size(limit)}, the most accepted")
    return data


def _a(what: str) -> str:
    return ("an " if what[:1] in "aeiou" else "a ") + what


def _size(n: int) -> str:
    return f"{n >> 30} GiB" if n >= 1 << 30 else f"{n >> 20} MiB"


def _native(path: str) -> bool:
    """OpenImageIO's Python binding takes only strings that encode as UTF-8."""
    try:
        path.encode("utf-8")
        return True
    except UnicodeEncodeError:
        return False


@contextlib.contextmanager
def oiio_readable(path: str):
    """A name OpenImageIO can open for `path`: itself, or a temporary copy with an ASCII name."""
    if _native(path):
        yield path
        return
    folder = tempfile.mkdtemp(prefix="gi-read-")
    try:
        tmp = os.path.join(folder, "input" + _ascii_ext(path))
        shutil.copyfile(path, tmp)
        yield tmp
    finally:
        shutil.rmtree(folder, ignore_errors=True)


@contextlib.contextmanager
def oiio_writable(tmp: str):
    """A name OpenImageIO can write for `tmp` (a temporary file beside the output): itself, or
    a file in the system's temporary folder that is copied onto `tmp` afterwards."""
    if _native(tmp):
        yield tmp
        return
    folder = tempfile.mkdtemp(prefix="gi-write-")
    try:
        name = os.path.join(folder, "output" + _ascii_ext(tmp))
        yield name
        shutil.copyfile(name, tmp)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _ascii_ext(path: str) -> str:
    ext = os.path.splitext(path)[1]
    return ext if ext.isascii() and _native(ext) else ""


# --------------------------------------------------------------------------------------------
# outputs


def sniff(path: str) -> str | None:
    """What an existing file holds, by its first bytes: "image", "checkpoint", "xml", "json",
    "empty", or None (something else: text, a scene, ...)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(64)
    except OSError:
        return None
    if not head:
        return "empty"
    for magic, kind in _MAGIC:
        if head.startswith(magic):
            return kind
    text = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    if text.startswith(b"<?xml") or text.startswith(b"<scene"):
        return "xml"
    if text[:1] in (b"{", b"["):
        return "json"
    return None


def _same(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def check_outputs(outputs: list[tuple[str, str | None, str]], inputs: list, updates=None) -> None:
    """Check every output of a run before it starts (the module docstring's rules).

    Parameters
    ----------
    outputs : list of (flag, path, kind)
        `kind` is a key of `OUTPUT_EXTENSIONS`, or "folder" (a folder to create or fill).
        Entries whose path is None (a flag not given) are skipped.
    inputs : list of path
        The files the run reads (None entries skipped).
    updates : path, optional
        The one input a "checkpoint" output may name: the checkpoint a ``--resume`` continues.

    Raises
    ------
    PathError
        One line naming the flag, the path and the rule broken.
    """
    given = [(flag, os.fsdecode(p), kind) for flag, p, kind in outputs if p is not None]
    ins = [os.fsdecode(p) for p in inputs if p is not None]
    for i, (flag, p, kind) in enumerate(given):
        where = f"{flag} {shown(p)}" if flag else shown(p)
        if kind == "folder":
            _check_folder(where, p)
        else:
            _check_file(where, p, kind)
        for q in ins:
            if kind == "checkpoint" and updates is not None and q == os.fsdecode(updates):
                continue
            if os.path.exists(q) and _same(p, q):
                raise PathError(f"{where}: is an input of this run ({shown(q)}); it would be overwritten")
        for flag2, q, _ in given[:i]:
            if _same(p, q):
                raise PathError(f"{where}: {flag2 or 'another output'} writes the same file")


def _check_file(where: str, p: str, kind: str) -> None:
    ext = os.path.splitext(p)[1].lower()
    allowed = OUTPUT_EXTENSIONS[kind]
    if ext not in allowed and kind == "image":
        raise PathError(f"{where}: unknown image extension '{ext}' (use one of {', '.join(sorted(allowed))})")
    if ext not in allowed:
        raise PathError(
            f"{where}: the extension '{ext}' does not match what is written ({_KIND_NAMES[kind]}: "
            f"{', '.join(allowed)})"
        )
    folder = os.path.dirname(os.path.abspath(p))
    if not os.path.isdir(folder):
        raise PathError(f"{where}: folder '{shown(folder)}' does not exist")
    if not os.access(folder, os.W_OK):
        raise PathError(f"{where}: folder '{shown(folder)}' is not writable")
    if os.path.isdir(p):
        raise PathError(f"{where}: is a folder")
    if os.path.lexists(p):
        if os.path.exists(p) and not os.path.isfile(p):
            raise PathError(f"{where}: exists and is not a regular file")
        have = sniff(p)
        wants = "image" if kind == "png" else kind
        if have not in (wants, "empty"):
            what = _KIND_NAMES.get(have, "a file of another kind") if have else "a file of another kind"
            raise PathError(
                f"{where}: exists and holds {what}, not {_KIND_NAMES[kind]}: it is not overwritten "
                "(remove it or choose another name)"
            )


def _check_folder(where: str, p: str) -> None:
    if os.path.exists(p) and not os.path.isdir(p):
        raise PathError(f"{where}: exists and is not a folder")
    parent = os.path.dirname(os.path.abspath(p))
    if not os.path.isdir(p) and not os.path.isdir(parent):
        raise PathError(f"{where}: folder '{shown(parent)}' does not exist")
    target = p if os.path.isdir(p) else parent
    if not os.access(target, os.W_OK):
        raise PathError(f"{where}: folder '{shown(target)}' is not writable")
