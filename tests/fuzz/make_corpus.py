#!/usr/bin/env python3
"""Writes the seed corpora tests/fuzz/corpus/<target>/ (small files shaped like the real ones).

Run from anywhere: python3 tests/fuzz/make_corpus.py. The output is checked in; rerun after a
change here. Multi-file inputs (fakenect, tum) use the section format of fuzz_support.hpp:
the first file, then `\\n@@ NAME\\n` + bytes for each further file.
The `regression-*` files beside the generated ones are inputs the fuzzers found (docs/HARDENING.md);
they are kept as they were found, not generated here.
"""
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "corpus")


def put(target, name, data):
    d = os.path.join(OUT, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def sections(first, files):
    out = first if isinstance(first, bytes) else first.encode()
    for name, body in files:
        out += b"\n@@ " + name.encode() + b"\n" + (body if isinstance(body, bytes) else body.encode())
    return out


def p5(w, h, values=None, maxval=65535):
    px = values or [(600 + 13 * i) % 2048 for i in range(w * h)]
    return f"P5 {w} {h} {maxval}\n".encode() + b"".join(struct.pack("<H", v) for v in px)


def p6(w, h):
    return f"P6 {w} {h} 255\n".encode() + bytes((7 * i) % 256 for i in range(w * h * 3))


def png(w, h, depth16):
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    if depth16:
        ihdr = struct.pack(">IIBBBBB", w, h, 16, 0, 0, 0, 0)
        row = b"\0" + b"".join(struct.pack(">H", 5000 + (x % 50) * 20) for x in range(w))
    else:
        ihdr = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
        row = b"\0" + bytes((x * 3 + c) % 256 for x in range(w) for c in range(3))
    raw = row * h
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw, 9)) +
            chunk(b"IEND", b""))


CAL4 = """name: "fuzz-4x4"
depth: {fx: 3.6, fy: 3.6, cx: 1.5, cy: 1.5, width: 4, height: 4}
rgb: {fx: 3.2, fy: 3.2, cx: 1.5, cy: 1.5, width: 4, height: 4}
R_CD: [1, 0, 0, 0, 1, 0, 0, 0, 1]
t_CD: [0.025, 0, 0]
disparity: {a: 351.3, b: 1092.5, min_raw: 0, max_raw: 2046, min_z: 0.3, max_z: 10.0}
"""


def main():
    # PNM
    put("pnm", "p5_4x4_u16le.pgm", p5(4, 4))
    put("pnm", "p6_4x4.ppm", p6(4, 4))
    put("pnm", "p5_comment.pgm", b"P5\n# from fakenect\n2 2\n65535\n" + b"\x01\x02" * 4)
    put("pnm", "p5_maxval255.pgm", b"P5 3 1 255\n\x01\x02\x03")
    put("pnm", "p6_truncated.ppm", b"P6 4 4 255\n" + b"\x10" * 20)

    # dump names (as in a real INDEX.txt)
    put("dump_name", "depth", "d-1513096835.219278-2320228015.pgm")
    put("dump_name", "rgb", "r-1513096835.217482-2321038574.ppm")
    put("dump_name", "accel", "a-1513096835.222145-2320228015.dump")
    put("dump_name", "written", "d-0.033333-0.pgm")

    # fakenect dumps: 4x4 frames via calibration.yaml
    d1, d2 = "d-1513096835.219278-2320228015.pgm", "d-1513096835.246917-2322230170.pgm"
    r1, a1 = "r-1513096835.217482-2321038574.ppm", "a-1513096835.222145-2320228015.dump"
    accel = struct.pack("<hhhbB", 12, -820, 40, -3, 0) + b"\0" * 4
    index = "\n".join([r1, d1, a1, d2]) + "\n"
    put("fakenect", "two_frames", sections(index, [("calibration.yaml", CAL4), (d1, p5(4, 4)),
                                                   (r1, p6(4, 4)), (a1, accel), (d2, p5(4, 4))]))
    put("fakenect", "labels", sections(d1 + "\n", [("calibration.yaml", CAL4), (d1, p5(4, 4)),
                                                   ("labels/0.png", png(4, 4, True))]))
    put("fakenect", "default_calibration_missing_files", sections(index, []))
    put("fakenect", "backwards_and_junk", sections(d2 + "\r\n" + d1 + "\nnot-a-file\n\n",
                                                   [("calibration.yaml", CAL4), (d2, p5(4, 4))]))

    # TUM sequences (the default calibration wants 640x480)
    depth_txt = "# depth maps\n# file: 'rgbd_dataset_freiburg1_desk.bag'\n# timestamp filename\n"
    rgb_txt = "# color images\n# file: 'rgbd_dataset_freiburg1_desk.bag'\n# timestamp filename\n"
    put("tum", "one_pair", sections(depth_txt + "1305031453.374112 depth/1305031453.374112.png\n",
                                    [("rgb.txt", rgb_txt + "1305031453.359684 rgb.png\n"),
                                     ("1305031453.374112.png", png(640, 480, True)),
                                     ("rgb.png", png(640, 480, False))]))
    put("tum", "lists_only", sections(depth_txt + "1.0 d1.png\n1.5 d2.png\n",
                                      [("rgb.txt", rgb_txt + "0.99 c1.png\n1.49 c2.png\n")]))
    put("tum", "flat_pair", sections("1.0 d.png\n", [("rgb.txt", "1.01 c.png\n"),
                                                     ("d.png", png(640, 480, True)),
                                                     ("c.png", png(640, 480, False))]))

    # PCD: 4x4 organised clouds as drivers/pcd reads them (OSD learn*.pcd: x y z rgba, label)
    pts = []
    for v in range(4):
        for u in range(4):
            z = 1.0 + 0.01 * u
            pts.append(((u - 1.5) * z / 3.2, (v - 1.5) * z / 3.2, z, 0x00804020 + u, v % 3))
    head = ("# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgba label\n"
            "SIZE 4 4 4 4 4\nTYPE F F F U U\nCOUNT 1 1 1 1 1\nWIDTH 4\nHEIGHT 4\n"
            "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 16\n")
    ascii_body = "".join(f"{x:.6f} {y:.6f} {z:.6f} {c} {l}\n" for x, y, z, c, l in pts)
    put("pcd", "ascii_4x4.pcd", head + "DATA ascii\n" + ascii_body)
    binary = b"".join(struct.pack("<fffII", *p) for p in pts)
    put("pcd", "binary_4x4.pcd", head.encode() + b"DATA binary\n" + binary)
    # binary_compressed: fields one after another, LZF-coded as literal runs of <= 32 bytes
    soa = b"".join(b"".join(struct.pack("<f" if k < 3 else "<I", p[k]) for p in pts) for k in range(5))
    lzf = b"".join(bytes([len(soa[i:i + 32]) - 1]) + soa[i:i + 32] for i in range(0, len(soa), 32))
    put("pcd", "compressed_4x4.pcd", head.encode() + b"DATA binary_compressed\n" +
        struct.pack("<II", len(lzf), len(soa)) + lzf)
    nolabel = head.replace(" label", "").replace("SIZE 4 4 4 4 4", "SIZE 4 4 4 4").replace(
        "TYPE F F F U U", "TYPE F F F F").replace("COUNT 1 1 1 1 1", "COUNT 1 1 1 1").replace("rgba", "rgb")
    put("pcd", "rgb_float_nan.pcd", nolabel + "DATA ascii\n" +
        "".join("nan nan nan 0\n" if i % 5 == 0 else f"{x} {y} {z} 4.2108e+06\n"
                for i, (x, y, z, c, l) in enumerate(pts)))

    # calibration YAML
    with open(os.path.join(HERE, "..", "..", "config", "calibration", "nyu-kinect.yaml"), "rb") as f:
        put("calibration", "nyu-kinect.yaml", f.read())
    put("calibration", "fuzz-4x4.yaml", CAL4)
    put("calibration", "registered.yaml",
        "name: tum-default\ndepth:\n  fx: 525\n  fy: 525\n  cx: 319.5\n  cy: 239.5\n"
        "rgb:\n  fx: 525\n  fy: 525\n  cx: 319.5\n  cy: 239.5\nt_CD: [0, 0, 0]\n")

    # relations JSON of `unstack order`
    with open(os.path.join(HERE, "..", "data", "relations", "fig3.json"), "rb") as f:
        put("relations", "fig3.json", f.read())
    put("relations", "stack.json", '{"objects": ["table", "box", "cup"], "relations": ['
        '{"supporter": "table", "supported": "box", "type": "below"},'
        '{"supporter": "box", "supported": "cup", "type": "contain", "probability": 0.5}]}')
    put("relations", "cycle.json", '{"objects": ["a", "b"], "relations": ['
        '{"supporter": "a", "supported": "b", "type": "side"},'
        '{"supporter": "b", "supported": "a", "type": "side"}]}')
    put("relations", "lone.json", '{"objects": ["O"], "relations": []}')


if __name__ == "__main__":
    main()
