# The paper's blocking (Fig. 6a, section II): two NACA 0012 airfoils spanning
# a channel in one control grid, design variables only on its outer faces,
# the outer surfaces held by internal boundary conditions. `cgrid check
# fig6.yaml` reports every variable blocked. The remedy `cgrid demo fig6`
# shows: a grid per airfoil, from the channel's middle out, its design face
# in the middle (replace control_grids and associations accordingly).
geometries:
  - {name: top, file: fig6_top.dat}
  - {name: bottom, file: fig6_bottom.dat}
control_grids:
  - name: channel
    dims: [21, 11]
    box: {lo: [0, -0.5], hi: [1, 0.5]}
    faces:
      imin: fixed
      imax: fixed
      jmin: {type: design, even: 8, direction: [0, 1]}
      jmax: {type: design, even: 8, direction: [0, 1]}
fixed_points:
  - {geometry: top, range: [0, 50]}      # its upper surface
  - {geometry: bottom, range: [50, 100]} # its lower surface
