"""User-space instructions retired by this process, from Linux's
perf_event_open (the counter ``perf stat -e instructions:u`` reads):
a measure of work that, unlike the wall clock, does not move with the
machine's load or its steal time (on this shared 2-core machine the wall
clock of one run moved by 2x within an hour, the instructions by under
1 %). ``Counter()`` is None where the kernel or the machine does not
offer it (another OS, a VM without counters, perf_event_paranoid > 2).

    counter = Counter()
    with counter:
        work()
    counter.instructions
"""

import ctypes
import os
import platform
import struct

_SYSCALL = {"x86_64": 298, "aarch64": 241}
_ENABLE, _DISABLE, _RESET = 0x2400, 0x2401, 0x2403   # PERF_EVENT_IOC_*


class _Attributes(ctypes.Structure):
    """struct perf_event_attr up to config2 (PERF_ATTR_SIZE_VER1)."""
    _fields_ = [("type", ctypes.c_uint32), ("size", ctypes.c_uint32),
                ("config", ctypes.c_uint64),
                ("sample_period", ctypes.c_uint64),
                ("sample_type", ctypes.c_uint64),
                ("read_format", ctypes.c_uint64),
                ("flags", ctypes.c_uint64),
                ("wakeup_events", ctypes.c_uint32),
                ("bp_type", ctypes.c_uint32),
                ("config1", ctypes.c_uint64),
                ("config2", ctypes.c_uint64)]


class _Counter:
    def __init__(self, libc, fd: int):
        self._libc, self._fd, self.instructions = libc, fd, None

    def __enter__(self):
        self._libc.ioctl(self._fd, _RESET, 0)
        self._libc.ioctl(self._fd, _ENABLE, 0)
        return self

    def __exit__(self, *exc):
        self._libc.ioctl(self._fd, _DISABLE, 0)
        self.instructions = struct.unpack("q", os.read(self._fd, 8))[0]
        return False


def Counter():
    """A counter of this process's user-space instructions (all its
    threads: ``inherit``), or None where there is none."""
    number = _SYSCALL.get(platform.machine())
    if platform.system() != "Linux" or number is None:
        return None
    attributes = _Attributes(type=0, config=1,         # HARDWARE, INSTRUCTIONS
                             size=ctypes.sizeof(_Attributes),
                             # disabled | inherit | exclude_kernel |
                             # exclude_hv
                             flags=1 | 2 | 32 | 64)
    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long
    fd = libc.syscall(number, ctypes.byref(attributes), 0, -1, -1, 0)
    return _Counter(libc, fd) if fd >= 0 else None
