#!/usr/bin/env python3
"""The cost, per replaced 1.5 MB file, of three ways to put a new output in
place on the file system holding FOLDER: a rename over the old file
(`plain`), the exchange snakephase once used (`renameat2` RENAME_EXCHANGE,
then unlink), and what `export::OutputSet` does now (exclusive create under
a random name, flock, a second link to the old file kept until the commit
ends, rename, unlink). Usage: bench/commit_cost.py FOLDER"""
import ctypes, os, time, fcntl, statistics, sys
libc = ctypes.CDLL(None, use_errno=True)
RENAME_EXCHANGE = 2
AT_FDCWD = -100
d = sys.argv[1]; os.makedirs(d, exist_ok=True); os.chdir(d)
data = os.urandom(1_500_000)
target = "o.csv"
open(target, "wb").write(data)
def write(name, excl=False):
    flags = os.O_RDWR | os.O_CREAT | (os.O_EXCL if excl else os.O_TRUNC)
    fd = os.open(name, flags, 0o666)
    os.write(fd, data)
    return fd
def plain():
    fd = write(".t.tmp"); os.close(fd)
    t = time.perf_counter(); os.rename(".t.tmp", target); return time.perf_counter() - t
def exchange():
    fd = write(".t.tmp"); os.close(fd)
    t = time.perf_counter()
    r = libc.renameat2(AT_FDCWD, b".t.tmp", AT_FDCWD, target.encode(), RENAME_EXCHANGE)
    assert r == 0
    os.unlink(".t.tmp"); return time.perf_counter() - t
def checked():
    name = ".snakephase-%016x.tmp" % int.from_bytes(os.urandom(8), "little")
    fd = write(name, excl=True); fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    t = time.perf_counter()
    kept = ".snakephase-%016x.tmp" % int.from_bytes(os.urandom(8), "little")
    os.link(target, kept); os.rename(name, target); os.unlink(kept)
    dt = time.perf_counter() - t
    os.close(fd); return dt
for f in (plain, exchange, checked, plain, exchange, checked):
    xs = [f() for _ in range(200)]
    print(f"{f.__name__:9s} median {statistics.median(xs)*1e3:.3f} ms  p90 {sorted(xs)[180]*1e3:.3f} ms")
