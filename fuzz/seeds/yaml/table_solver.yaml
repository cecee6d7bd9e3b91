table: {mode: free, memory_cap: 1000000}
solver: {method: multigrid, mg_pre: 1, mg_post: 3, rtol: 1.0e-9}
geometries:
  - {name: a, naca: "0012", points: 41}
control_grids:
  - name: box
    dims: [9, 5]
    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}
    faces:
      jmin: {type: design, even: 3, direction: [0, 1]}
