# NASA Rotor 37, 36 blades: one twisted control grid per blade, one table
# for the row (docs/rows.md). `cgrid demo rotor37 -o DIR` writes this file
# with rotor37_blade.dat (blade points, cm) and rotor37_grid.x (the grid of
# blade 0, Plot3D) into DIR; then: cgrid build DIR/rotor37.yaml
geometries:
  - {name: blade, file: rotor37_blade.dat, dim: 3}
control_grids:
  - name: passage
    file: rotor37_grid.x             # 33 x 9 x 17: chord, across, span
    stations: {i: [0.2, 0.4, 0.6, 0.8], k: [0.25, 0.5, 0.75]}
    faces:                           # imin, imax, kmin (hub), kmax (shroud) fixed
      jmin: {type: design, direction: normal}   # the blade's two sides
      jmax: {type: design, direction: normal}
    copies: {count: 36, axis: [0, 0, 1], shared: true, geometries: [blade]}
