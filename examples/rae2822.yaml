# The paper's Fig. 10 set-up as a geometric fit: NACA 0012 (data/naca0012.dat)
# reshaped toward RAE 2822 by 23 + 23 vertical design variables (`cgrid demo
# rae2822` runs it; by hand, from this folder:
#   cgrid fit rae2822.yaml --target naca0012=../data/rae2822.dat --curve -o fit-out
# the target has 129 points against 160: --curve fits the distance to it).
geometries:
  - {name: naca0012, file: ../data/naca0012.dat}
solver: {rtol: 1.0e-12}
control_grids:
  - name: box
    dims: [81, 21]
    box: {lo: [-0.1, -0.1], hi: [1.1, 0.1]}
    faces:
      imin: fixed
      imax: fixed
      jmin: {type: design, even: 23, direction: [0, 1]}
      jmax: {type: design, even: 23, direction: [0, 1]}
