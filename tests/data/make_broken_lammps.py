#!/usr/bin/env python3
"""Derive the broken LAMMPS outputs of tests/data/broken/lammps from the GOOD
files there (written by LAMMPS itself: `WETCELL_WRITE_CORPUS=1 cargo test
--release --test integration -- lammps_corpus_good`). Each variant is one
kind of damage a real run can leave; MANIFEST.txt says what each must give."""
import os

D = os.path.join(os.path.dirname(os.path.abspath(__file__)), "broken", "lammps")


def rd(name):
    with open(os.path.join(D, name), "rb") as f:
        return f.read()


def wr(name, data):
    with open(os.path.join(D, name), "wb") as f:
        f.write(data)


def frames(b):
    """Split a dump into frames (each starts with ITEM: TIMESTEP)."""
    parts = b.split(b"ITEM: TIMESTEP\n")
    return [b"ITEM: TIMESTEP\n" + p for p in parts[1:]]


dump = rd("dump.wetcell")
fr = frames(dump)
lines = dump.split(b"\n")
wr("dump.wetcell.truncated-mid-line", b"\n".join(lines[:22]) + b"\n" + lines[22][:20])
wr("dump.wetcell.truncated-frames", b"".join(fr[:2]))
wr("dump.wetcell.empty", b"")
g = lines[:]
row = g[23].split(b" ")
row[3] = b"1.2x3"
g[23] = b" ".join(row)
wr("dump.wetcell.garbled-number", b"\n".join(g))
wr("dump.wetcell.missing-column", dump.replace(b"omegaz", b"omegaq"))
f1 = fr[1].split(b"\n")
f1[3] = b"2"
del f1[9 + 2]
wr("dump.wetcell.atom-missing", fr[0] + b"\n".join(f1) + fr[2])

tq = rd("torque.txt")
tl = tq.split(b"\n")
wr("torque.txt.truncated-mid-line", b"\n".join(tl[:3]) + b"\n" + tl[3][:4])
wr("torque.txt.too-few-rows", b"\n".join(tl[:3]) + b"\n")
wr("torque.txt.nan-torque", tq.replace(b"10 0 0 0", b"10 nan 0 0"))
wr("torque.txt.wrong-column-count", tq.replace(b"20 0 0 0", b"20 0 0"))
wr("torque.txt.empty", b"")

sc = rd("snap.contacts")
wr("snap.contacts.truncated-frames", b"".join(frames(sc)[:2]))
wr("snap.contacts.atom-id-outside", sc.replace(b"\n1 2 0.0020218885848117592", b"\n1 9 0.0020218885848117592"))
wr("snap.contacts.distance-mismatch", sc.replace(b"0.0020218885848117592", b"0.0030218885848117592"))
sl = sc.split(b"\n")
out = []
for l in sl:
    if l.startswith(b"ITEM: ENTRIES"):
        l = l.replace(b" c_pfr[7] ", b" ")
    elif l.startswith(b"1 2 "):
        l = b" ".join(l.split(b" ")[:8]) + b" "
    out.append(l)
wr("snap.contacts.wrong-column-count", b"\n".join(out))

sp = rd("snap.particles")
wr("snap.particles.truncated-frames", b"".join(frames(sp)[:2]))

log = rd("log.lammps")
cut = log.index(b"Loop time of")
wr("log.lammps.killed", log[:cut])
wr("log.lammps.error", log[:cut] + b"ERROR: Lost atoms: original 3 current 2 (src/thermo.cpp:481)\n")

screen = rd("screen.txt")
wr("screen.txt.error", screen + b"ERROR: Illegal fix move command (src/fix_move.cpp:95)\nLast command: fix spin rotating move rotate\n")
wr("screen.txt.error-on-proc", screen + b"ERROR on proc 1: Out of range atoms - cannot compute PPPM (src/KSPACE/pppm.cpp:1939)\n")

# Found by the fuzz test: a repeated step-0 row was accepted (the parser
# dropped one step-0 row and kept the other).
wr("torque.txt.repeated-row", tq.replace(b"0 0 0 0\n", b"0 0 0 0\n0 0 0 0\n", 1))
