# A small semantic map: 40 x 30 cells at 0.5 m, lower-left corner at (0, 0).
image: map.png
resolution: 0.5
origin: [0.0, 0.0, 0.0]
classes:
  - {name: grass, color: [0, 128, 0]}
  - {name: mud, color: [139, 69, 19]}
  - {name: asphalt, color: [128, 128, 128]}
  - {name: building, color: [0, 0, 0], obstacle: true}
