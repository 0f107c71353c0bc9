#!/usr/bin/python3
"""Generates examples/small: a 40 x 30 label map at 0.5 m/cell and two demonstrations.

Plain Python (zlib + struct) so it runs anywhere; the files it writes are committed."""
import os, struct, zlib

W, H = 40, 30
COLORS = {'g': (0, 128, 0), 'm': (139, 69, 19), '.': (128, 128, 128), '#': (0, 0, 0)}

rows = []
for r in range(H):
    row = []
    for c in range(W):
        ch = 'g'
        if 12 <= r <= 14 or 18 <= c <= 20:      # an asphalt cross
            ch = '.'
        if 3 <= r <= 8 and 3 <= c <= 12:        # a building
            ch = '#'
        if 20 <= r <= 26 and 26 <= c <= 34:     # a mud patch
            ch = 'm'
        row.append(ch)
    rows.append(''.join(row))

def png(path, rows):
    raw = b''.join(b'\x00' + bytes(v for ch in row for v in COLORS[ch]) for row in rows)
    def chunk(t, d):
        return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
    data = b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', W, H, 8, 2, 0, 0, 0))
    data += chunk(b'IDAT', zlib.compress(raw, 9)) + chunk(b'IEND', b'')
    open(path, 'wb').write(data)

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'small')
os.makedirs(here, exist_ok=True)
png(os.path.join(here, 'map.png'), rows)
open(os.path.join(here, 'map.yaml'), 'w').write("""# A small semantic map: 40 x 30 cells at 0.5 m, lower-left corner at (0, 0).
image: map.png
resolution: 0.5
origin: [0.0, 0.0, 0.0]
classes:
  - {name: grass, color: [0, 128, 0]}
  - {name: mud, color: [139, 69, 19]}
  - {name: asphalt, color: [128, 128, 128]}
  - {name: building, color: [0, 0, 0], obstacle: true}
""")
# Two drives along the road (world metres; y up, so row r is at y = (H - 1 - r + 0.5) * 0.5).
open(os.path.join(here, 'demos.csv'), 'w').write("""demo,x,y,t
a,0.75,7.75,0.0
a,5.0,8.25,1.0
a,9.75,8.0,2.0
a,9.75,11.0,3.0
a,9.75,14.25,4.0
b,19.25,8.0,0.0
b,14.0,7.75,1.0
b,9.75,8.25,2.0
b,9.75,4.0,3.0
b,9.25,0.25,4.0
""")
print('wrote', here)
