#!/usr/bin/env python3
"""Writes a small seed corpus of valid PLY and PCD files into corpus/ply and corpus/pcd.

Generated here (never copied from ../shared), so the corpus stays out of git.
Usage: python3 tests/fuzz/make_corpus.py   (from the repository root or anywhere)
"""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
PTS = [(0.5, 1.0, 2.0), (float("nan"), 0.0, 1.0), (-1.25, 2.5, 0.75), (3.0, -0.5, 1.5)]


def write(kind, name, data):
    d = os.path.join(HERE, "corpus", kind)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def ply(enc, xyz="float", colour=None, normals=False, label=None, lists=False, face=True):
    fmt = {"ascii": "ascii", "le": "binary_little_endian", "be": "binary_big_endian"}[enc]
    h = ["ply", f"format {fmt} 1.0", "comment seed", f"element vertex {len(PTS)}"]
    h += [f"property {xyz} {a}" for a in "xyz"]
    if normals:
        h += [f"property float {a}" for a in ("nx", "ny", "nz")]
    if colour:
        h += [f"property {colour} {a}" for a in ("red", "green", "blue")]
    if label:
        h += [f"property {label} label"]
    if lists:
        h += ["property list uchar int idx"]
    if face:
        h += ["element face 1", "property list uchar int vertex_indices"]
    h += ["end_header"]
    out = ("\n".join(h) + "\n").encode()
    e = ">" if enc == "be" else "<"
    code = {"float": "f", "double": "d", "uchar": "B", "ushort": "H", "int": "i", "uint": "I", "short": "h"}
    cval = {"uchar": 200, "ushort": 50000, "float": 0.5}
    for i, p in enumerate(PTS):
        vals = [(xyz, v) for v in p]
        if normals:
            vals += [("float", v) for v in (0.0, 0.0, 1.0)]
        if colour:
            vals += [(colour, cval[colour])] * 3
        if label:
            vals += [(label, i)]
        if enc == "ascii":
            row = [str(v) for _, v in vals]
            if lists:
                row += ["2", "1", "2"]
            out += (" ".join(row) + "\n").encode()
        else:
            for t, v in vals:
                out += struct.pack(e + code[t], v)
            if lists:
                out += struct.pack(e + "Bii", 2, 1, 2)
    if face:
        out += b"3 0 1 2\n" if enc == "ascii" else struct.pack(e + "Biii", 3, 0, 1, 2)
    return out


def lzf_literal(raw):
    out = b""
    for i in range(0, len(raw), 32):
        chunk = raw[i : i + 32]
        out += bytes([len(chunk) - 1]) + chunk
    return out


def pcd(data, fields=("x", "y", "z", "rgb"), w=2, h=2):
    types = {"x": "F", "y": "F", "z": "F", "rgb": "F", "rgba": "U", "label": "U"}
    head = (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
        f"FIELDS {' '.join(fields)}\nSIZE {' '.join('4' for _ in fields)}\n"
        f"TYPE {' '.join(types[f] for f in fields)}\nCOUNT {' '.join('1' for _ in fields)}\n"
        f"WIDTH {w}\nHEIGHT {h}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {w * h}\nDATA {data}\n"
    ).encode()
    rows = []
    for i, p in enumerate(PTS[: w * h]):
        row = []
        for f in fields:
            if f in "xyz":
                row.append(("f", p["xyz".index(f)]))
            elif f == "rgb":
                row.append(("I", 0x00FF8010))
            elif f == "rgba":
                row.append(("I", 0xFF123456))
            else:
                row.append(("I", i))
        rows.append(row)
    if data == "ascii":
        body = "".join(" ".join(str(v) for _, v in r) + "\n" for r in rows).encode()
    elif data == "binary":
        body = b"".join(struct.pack("<" + t, v) for r in rows for t, v in r)
    else:
        raw = b"".join(struct.pack("<" + r[k][0], r[k][1]) for k in range(len(fields)) for r in rows)
        packed = lzf_literal(raw)
        body = struct.pack("<II", len(packed), len(raw)) + packed
    return head + body


def main():
    write("ply", "ascii_faces", ply("ascii", colour="uchar"))
    write("ply", "le_float_rgb", ply("le", colour="uchar"))
    write("ply", "le_double_normals", ply("le", xyz="double", normals=True, face=False))
    write("ply", "be_ushort_label", ply("be", colour="ushort", label="int"))
    write("ply", "be_lists", ply("be", lists=True, colour="float"))
    write("ply", "ascii_lists_label", ply("ascii", lists=True, label="uint", normals=True))
    write("pcd", "ascii_rgb", pcd("ascii"))
    write("pcd", "binary_rgb", pcd("binary"))
    write("pcd", "compressed_rgb", pcd("binary_compressed"))
    write("pcd", "compressed_label_rgba", pcd("binary_compressed", ("label", "x", "y", "z", "rgba"), 4, 1))
    write("pcd", "binary_xyz", pcd("binary", ("x", "y", "z"), 4, 1))
    # A real LZF stream with back references (PCL writes these).
    raw = bytes(range(8)) * 6
    # literal of 8 bytes, then 5 back references of length 6 + 2 = 8 at distance 7 + 1 = 8.
    lz = bytes([7]) + raw[:8] + bytes([6 << 5, 7]) * 5
    head = pcd("binary", ("x", "y", "z"), 4, 1).split(b"DATA")[0] + b"DATA binary_compressed\n"
    write("pcd", "compressed_backref", head + struct.pack("<II", len(lz), 48) + lz)


if __name__ == "__main__":
    main()
