#!/usr/bin/env python3
"""Write checker.png: a 256x128 8-bit RGB checkerboard of 16x16-texel cells.

Standard library only (zlib + struct). Usage: python3 make_checker.py [out.png]
"""
import os
import struct
import sys
import zlib

WIDTH, HEIGHT, CELL = 256, 128, 16
COLOR_A = (230, 200, 40)   # cell (0, 0), top-left
COLOR_B = (30, 60, 160)


def chunk(tag, data):
    body = tag + data
    return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)


def make_png(width, height, cell, a, b):
    rows = bytearray()
    for y in range(height):
        rows.append(0)  # filter type: None
        for x in range(width):
            rows.extend(a if ((x // cell) + (y // cell)) % 2 == 0 else b)
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)  # 8-bit, truecolour RGB
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
            + chunk(b"IDAT", zlib.compress(bytes(rows), 9)) + chunk(b"IEND", b""))


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "checker.png")
    with open(out, "wb") as f:
        f.write(make_png(WIDTH, HEIGHT, CELL, COLOR_A, COLOR_B))
    print(f"wrote {out} ({WIDTH}x{HEIGHT}, {CELL}px cells)")


if __name__ == "__main__":
    main()
