"""The vehicle side of MAVLink FTP, as PX4 main's MavlinkFTP answers it (src/modules/mavlink/
mavlink_ftp.cpp @1a6b12e9, mavlink_ftp_param.{h,cpp}, 2026: the single-session server with the
virtual parameter file), without sockets: a request in, the replies out.

What PX4 does and the stub does too:
- requests for our sysid (or 0) and component 1 (or 0); replies to the sender's sysid / compid,
  seq = request seq + 1, req_opcode = the request's opcode, opcode ACK (128) or NAK (129) with the
  error in data[0] (and errno in data[1] for FailErrno); an ENOENT FailErrno goes out as
  FileNotFound (10). A request whose seq is one below the last small reply's is a retransmission:
  that reply is sent again, the request not redone.
- one session, always id 0: an open closes the session already open; Read, BurstRead, Write and
  Terminate need session 0 open (else NAK InvalidSession); ResetSessions closes it; 30 s without
  any request closes it.
- `@PARAM/param.pck[?start=N&count=N&withdefaults=0|1]`: the parameters as a virtual file in
  ArduPilot's packed format (header magic 0x671B, or 0x671C with defaults; entries with the name's
  common prefix elided, int32 as type 3, float as type 4, a default only where it differs, zero
  padding so no value straddles a 239-byte block). A bad query is NAK FailErrno EINVAL.
  Writing it (CreateFile / WriteFile / TerminateSession) uploads parameters: magic 0x671B, the
  header's third field the file length, unknown names skipped.
- ReadFile (the requested size) and BurstReadFile (a burst: 239-byte packets whatever size was
  asked, the last one NAK EOF; a new burst needed after 35 000 bytes), ListDirectory and
  ListDirectoryWithTime ('F'/'D' entries, NAK EOF past the end or for an empty directory),
  TerminateSession (NAK InvalidSession without one), None (ACK), unknown opcodes (NAK
  UnknownCommand), size > 239 (NAK InvalidDataSize), ".." in a path (NAK FailFileProtected).

Not emulated: a real file system. The stub's root holds an empty `log` directory (PX4
SITL's storage log directory, `@MAV_LOG`) and `etc/extras/component_general.json.xz`, the general
component metadata (component_metadata.py); every other path is not found, and writes outside
`@PARAM/param.pck` (create, remove, rename, truncate, mkdir, rmdir) are refused as PX4 refuses
them outside its storage directory (FailFileProtected). A parameter upload is applied when the
session is terminated, not entry by entry as it arrives.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from enum import IntEnum
from urllib.parse import parse_qsl

from ..vehicle.params import PX4_PARAMS, ParamDef, ParamStore, ParamType
from ..wire.messages import FtpIn, FtpOut
from .component_metadata import FILES

MAX_DATA = 239  # kMaxDataLength: the 251-byte payload minus the 12-byte header
_HEADER = struct.Struct("<HBBBBBBI")
IDLE_CLOSE_S = 30.0
BURST_CHUNK_BYTES = 35000
PARAM_PATH = "@PARAM/param.pck"
_MAGIC, _MAGIC_DEFAULTS = 0x671B, 0x671C
_TYPE_INT32, _TYPE_FLOAT = 3, 4
_ENOENT, _EISDIR, _EINVAL = 2, 21, 22
_DIRS: dict[str, tuple[str, ...]] = {  # directory -> its subdirectories
    "/": ("etc", "log"), "/etc": ("extras",), "/etc/extras": (), "/log": (),
}


class Op(IntEnum):
    NONE = 0
    TERMINATE_SESSION = 1
    RESET_SESSIONS = 2
    LIST_DIRECTORY = 3
    OPEN_FILE_RO = 4
    READ_FILE = 5
    CREATE_FILE = 6
    WRITE_FILE = 7
    REMOVE_FILE = 8
    CREATE_DIRECTORY = 9
    REMOVE_DIRECTORY = 10
    OPEN_FILE_WO = 11
    TRUNCATE_FILE = 12
    RENAME = 13
    CALC_FILE_CRC32 = 14
    BURST_READ_FILE = 15
    LIST_DIRECTORY_WITH_TIME = 16
    ACK = 128
    NAK = 129


class Err(IntEnum):
    FAIL = 1
    FAIL_ERRNO = 2
    INVALID_DATA_SIZE = 3
    INVALID_SESSION = 4
    NO_SESSIONS_AVAILABLE = 5
    EOF = 6
    UNKNOWN_COMMAND = 7
    FAIL_FILE_EXISTS = 8
    FAIL_FILE_PROTECTED = 9
    FILE_NOT_FOUND = 10


class FtpError(Exception):
    def __init__(self, code: Err, errno: int = 0) -> None:
        super().__init__(code.name)
        self.code, self.errno = code, errno


@dataclass
class Header:
    seq: int
    session: int
    opcode: int
    size: int
    req_opcode: int
    burst_complete: int
    offset: int
    data: bytes

    @classmethod
    def parse(cls, payload: bytes) -> Header:
        raw = payload.ljust(_HEADER.size + MAX_DATA, b"\0")
        seq, session, opcode, size, req, burst, _pad, offset = _HEADER.unpack_from(raw)
        return cls(seq, session, opcode, size, req, burst, offset, raw[_HEADER.size:])

    def pack(self) -> bytes:
        head = _HEADER.pack(self.seq & 0xFFFF, self.session, self.opcode, self.size, self.req_opcode,
                            self.burst_complete, 0, self.offset & 0xFFFFFFFF)
        return head + self.data[: self.size].ljust(MAX_DATA, b"\0")

    def text(self) -> str:
        """The data as a path, cut at the first NUL (PX4's _data_as_cstring)."""
        return self.data[: min(self.size, MAX_DATA - 1)].split(b"\0", 1)[0].decode("latin-1")


# ----- @PARAM/param.pck ------------------------------------------------------------------------


def _value_bytes(definition: ParamDef, value: float) -> bytes:
    if definition.type == ParamType.INT32:
        return struct.pack("<i", int(value))
    return struct.pack("<f", value)


def pack_params(store: ParamStore, query: str, block_size: int = MAX_DATA) -> bytes | None:
    """The packed parameter file for a query (None when PX4's ParamPckFile::open() refuses it)."""
    args = {k: v for k, v in parse_qsl(query, keep_blank_values=True)}
    try:
        start, count, with_defaults = (int(args.get(k, "0") or 0) for k in ("start", "count", "withdefaults"))
    except ValueError:
        return None
    used = len(PX4_PARAMS)
    if start < 0 or start >= used or not 0 <= count < 0xFFFF or with_defaults not in (0, 1):
        return None
    num = used - start if count == 0 else min(count, used - start)
    out = bytearray(struct.pack("<HHH", _MAGIC_DEFAULTS if with_defaults else _MAGIC, num, used))
    previous = ""
    for definition in PX4_PARAMS[start : start + num]:
        name = definition.name
        common = 0
        while common < min(len(name), len(previous)) and name[common] == previous[common]:
            common += 1
        suffix = name[common:] or name[-1]  # the encoding cannot express an empty suffix
        common = len(name) - len(suffix)
        value = _value_bytes(definition, store[name])
        default = _value_bytes(definition, definition.default)
        add_default = bool(with_defaults) and value != default
        data = value + (default if add_default else b"")
        entry = bytes([(_TYPE_INT32 if definition.type == ParamType.INT32 else _TYPE_FLOAT) | (0x10 * add_default),
                       common | ((len(suffix) - 1) << 4)]) + suffix.encode("ascii") + data
        end_mod = (len(out) + len(entry)) % block_size
        if 0 < end_mod < len(data):
            out.extend(bytes(len(data) - end_mod))  # keep the value inside one read block
        out.extend(entry)
        previous = name
    return bytes(out)


def apply_param_upload(store: ParamStore, data: bytes) -> bool:
    """Apply an uploaded packed file (magic 0x671B, third header field = file length); False if
    it is malformed. Unknown names are skipped; int8 / int16 values are widened."""
    if len(data) < 6:
        return False
    magic, num, length = struct.unpack_from("<HHH", data)
    if magic != _MAGIC or length != len(data):
        return False
    sizes = {1: (1, "<b"), 2: (2, "<h"), 3: (4, "<i"), 4: (4, "<f")}
    index, previous, seen = 6, "", 0
    while index < len(data):
        if data[index] == 0:
            index += 1
            continue
        if index + 2 > len(data) or data[index] & 0x0F not in sizes or data[index] & 0xF0:
            return False
        size, fmt = sizes[data[index] & 0x0F]
        common, name_len = data[index + 1] & 0x0F, (data[index + 1] >> 4) + 1
        end = index + 2 + name_len + size
        if end > len(data) or common > len(previous):
            return False
        name = previous[:common] + data[index + 2 : index + 2 + name_len].decode("latin-1")
        (value,) = struct.unpack(fmt, data[end - size : end])
        if name in store and math.isfinite(value):
            store.set(name, float(value))
        previous, index, seen = name, end, seen + 1
    return bool(seen == num)


# ----- sessions and the server -----------------------------------------------------------------


@dataclass
class Session:
    data: bytes = b""  # the open file's content (the stub's files are all virtual)
    upload: bytearray | None = None  # a param.pck being written
    streaming: bool = False
    stream_offset: int = 0
    stream_seq: int = 0
    stream_sent: int = 0


@dataclass
class FtpServer:
    store: ParamStore
    sysid: int
    compid: int = 1
    session: Session | None = None
    _last_access_s: float = -math.inf
    _last_reply: tuple[int, int, FtpOut] | None = None  # (sysid, compid, reply) of the last small reply

    def on_request(self, src: tuple[int, int], msg: FtpIn, wall_s: float) -> list[FtpOut]:
        if msg.target_system not in (0, self.sysid) or msg.target_component not in (0, self.compid):
            return []
        if wall_s - self._last_access_s > IDLE_CLOSE_S:
            self.session = None
        self._last_access_s = wall_s
        req = Header.parse(msg.payload)
        last = self._last_reply
        if last is not None and last[:2] == src and (req.seq + 1) & 0xFFFF == Header.parse(last[2].payload).seq:
            return [last[2]]  # our reply got lost and the client asked again
        opcode = req.opcode
        try:
            if req.size > MAX_DATA:
                raise FtpError(Err.INVALID_DATA_SIZE)
            if opcode == Op.BURST_READ_FILE:
                session = self._session(req)
                session.streaming, session.stream_offset, session.stream_sent = True, req.offset, 0
                session.stream_seq = req.seq + 1
                self._last_reply = None
                return self._burst(session, src)
            reply = self._work(req)
        except FtpError as e:
            reply = Header(req.seq, req.session, Op.NAK, 1, opcode, req.burst_complete, req.offset,
                           bytes([Err.FILE_NOT_FOUND if e.code == Err.FAIL_ERRNO and e.errno == _ENOENT else e.code]))
            if reply.data[0] == Err.FAIL_ERRNO:
                reply.size, reply.data = 2, bytes([Err.FAIL_ERRNO, e.errno])
        reply.seq, reply.req_opcode = (req.seq + 1) & 0xFFFF, opcode
        out = FtpOut(0, src[0], src[1], reply.pack())
        self._last_reply = (src[0], src[1], out) if reply.size <= 4 else None
        return [out]

    def _ack(self, req: Header, data: bytes = b"", session: int | None = None) -> Header:
        return Header(req.seq, req.session if session is None else session, Op.ACK, len(data), req.opcode,
                      req.burst_complete, req.offset, data)

    def _session(self, req: Header) -> Session:
        if req.session != 0 or self.session is None:
            raise FtpError(Err.INVALID_SESSION)
        return self.session

    def _work(self, req: Header) -> Header:
        op = req.opcode
        if op == Op.NONE:
            return self._ack(req, req.data[: req.size])
        if op == Op.TERMINATE_SESSION:
            session = self._session(req)
            self.session = None
            if session.upload is not None and not apply_param_upload(self.store, bytes(session.upload)):
                raise FtpError(Err.FAIL_ERRNO, _EINVAL)
            return self._ack(req)
        if op == Op.RESET_SESSIONS:
            self.session = None
            return self._ack(req)
        if op in (Op.LIST_DIRECTORY, Op.LIST_DIRECTORY_WITH_TIME):
            return self._ack(req, self._list(req.text(), req.offset, op == Op.LIST_DIRECTORY_WITH_TIME))
        if op in (Op.OPEN_FILE_RO, Op.CREATE_FILE, Op.OPEN_FILE_WO):
            return self._open(req)
        if op == Op.READ_FILE:
            chunk = self._session(req).data[req.offset : req.offset + req.size]
            if not chunk:
                raise FtpError(Err.EOF)
            return self._ack(req, chunk)
        if op == Op.WRITE_FILE:
            return self._ack(req, struct.pack("<I", self._write(self._session(req), req)))
        if op == Op.CALC_FILE_CRC32:
            path = self._path(req.text())
            if path in _DIRS:
                raise FtpError(Err.FAIL_ERRNO, _EISDIR)
            raise FtpError(Err.FAIL_ERRNO, _ENOENT)
        if op in (Op.REMOVE_FILE, Op.CREATE_DIRECTORY, Op.REMOVE_DIRECTORY, Op.TRUNCATE_FILE, Op.RENAME):
            self._path(req.text())
            raise FtpError(Err.FAIL_FILE_PROTECTED)  # PX4 writes only under its storage directory
        raise FtpError(Err.UNKNOWN_COMMAND)

    @staticmethod
    def _path(text: str) -> str:
        if any(part == ".." for part in text.split("/")):
            raise FtpError(Err.FAIL_FILE_PROTECTED)  # _validatePath(): no directory traversal
        if text == "@MAV_LOG" or text.startswith("@MAV_LOG/"):
            text = "/log" + text[len("@MAV_LOG"):]
        path = "/" + text.strip("/")
        return path

    def _list(self, text: str, offset: int, with_time: bool) -> bytes:
        path = self._path(text)
        if path not in _DIRS:
            raise FtpError(Err.FILE_NOT_FOUND)
        entries = [b"D" + (f"{d}\t0\t0" if with_time else d).encode() + b"\0" for d in _DIRS[path]]
        for file_path, content in FILES.items():
            folder, _, name = file_path.rpartition("/")
            if (folder or "/") == path:
                entries.append(f"F{name}\t{len(content)}{chr(9) + '0' if with_time else ''}".encode() + b"\0")
        out = bytearray()
        for entry in entries[offset:]:
            if len(out) + len(entry) > MAX_DATA:
                break
            out.extend(entry)
        if not out:
            raise FtpError(Err.EOF)
        return bytes(out)

    def _open(self, req: Header) -> Header:
        self.session = None  # one session: a lost Terminate must not block the next open
        text = req.text()
        for_write = req.opcode != Op.OPEN_FILE_RO
        if text == PARAM_PATH or text.startswith(PARAM_PATH + "?"):
            if for_write:
                session = Session(upload=bytearray())
            else:
                packed = pack_params(self.store, text.partition("?")[2])
                if packed is None:
                    raise FtpError(Err.FAIL_ERRNO, _EINVAL)
                session = Session(data=packed)
        else:
            path = self._path(text)
            if for_write:
                raise FtpError(Err.FAIL_FILE_PROTECTED)
            if path not in FILES:
                raise FtpError(Err.FAIL_ERRNO, _EISDIR if path in _DIRS else _ENOENT)
            session = Session(data=FILES[path])
        self.session = session
        return self._ack(req, struct.pack("<I", len(session.data)), session=0)

    @staticmethod
    def _write(session: Session, req: Header) -> int:
        if session.upload is None:
            raise FtpError(Err.FAIL_FILE_PROTECTED)
        chunk = req.data[: req.size]
        upload = session.upload
        if req.offset > len(upload):
            raise FtpError(Err.FAIL_ERRNO, _EINVAL)  # a hole: ParamPckFile::write() refuses it
        upload[req.offset : req.offset + len(chunk)] = chunk
        return len(chunk)

    def _burst(self, session: Session, src: tuple[int, int]) -> list[FtpOut]:
        """A whole burst at once: over UDP PX4's send() loop is bounded by the link's free buffer
        only, which a loopback never fills."""
        out: list[FtpOut] = []
        while session.streaming:
            chunk = session.data[session.stream_offset : session.stream_offset + MAX_DATA]
            header = Header(session.stream_seq, 0, Op.ACK, len(chunk), Op.BURST_READ_FILE, 0,
                            session.stream_offset, chunk)
            session.stream_seq = (session.stream_seq + 1) & 0xFFFF
            if not chunk:
                header.opcode, header.size, header.data, header.burst_complete = Op.NAK, 1, bytes([Err.EOF]), 1
                session.streaming = False
            else:
                session.stream_offset += len(chunk)
                session.stream_sent += len(chunk)
                if session.stream_sent > BURST_CHUNK_BYTES:
                    header.burst_complete, session.streaming = 1, False
            out.append(FtpOut(0, src[0], src[1], header.pack()))
        return out
