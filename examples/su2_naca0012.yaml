# Deform the airfoil marker of SU2's NACA 0012 Euler mesh through a
# control grid; the far field and every other point stay where they are.
geometries:
  - name: mesh
    file: ../data/mesh_NACA0012_inv.su2
    markers: [airfoil]
control_grids:
  - name: box
    dims: [21, 11]
    box: {lo: [-0.1, -0.2], hi: [1.1, 0.2]}
    faces:
      jmin: {type: design, even: 6, direction: [0, 1]}
      jmax: {type: design, even: 6, direction: [0, 1]}
