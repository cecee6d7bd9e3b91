geometries:
  - {name: a, naca: "0012", points: 21}
control_grids:
  - name: g
    dims: [5, 4, 3]
    box: {lo: [-1, -1, -1], hi: [2, 1, 1]}
    stations: {i: [0.5], j: [0.5], k: [0, 1]}
    faces: {kmax: design}
