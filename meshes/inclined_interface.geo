// Two unit squares sharing one edge, the pair rotated by theta about the origin: an interface whose normal
// makes the angle theta with the x axis (the direction of a uniaxial load). Units: m, degrees.
// meshes/single_interface.geo is the case theta = 0.
// Structured (transfinite) mesh: each square is split into n x n cells of two triangles, n = Round(1/h).
// Physical groups (as single_interface.geo):
//   surfaces "left_block" (the square on the -n side), "right_block" (the square on the +n side)
//   curve    "interface"   the shared edge (insert interfaces here only)
//   curves   "left_face", "right_face" (the faces parallel to the interface), "bottom_face", "top_face"
//   points   "origin" (0,0), "far_corner" (the far end of the bottom faces)
// Parameters: h (m) and theta (degrees, default 50); override with `gmsh -setnumber h H -setnumber theta T`.
If (!Exists(h))
  h = 1;
EndIf
If (!Exists(theta))
  theta = 50;
EndIf
n = Round(1 / h);
If (n < 1)
  n = 1;
EndIf
c = Cos(theta * Pi / 180);
s = Sin(theta * Pi / 180);

// (x, y) of the unrotated layout mapped to (c x - s y, s x + c y)
Point(1) = {0, 0, 0};
Point(2) = {c, s, 0};
Point(3) = {2 * c, 2 * s, 0};
Point(4) = {2 * c - s, 2 * s + c, 0};
Point(5) = {c - s, s + c, 0};
Point(6) = {-s, c, 0};

Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 5};
Line(5) = {5, 6};
Line(6) = {6, 1};
Line(7) = {2, 5};

Curve Loop(1) = {1, 7, 5, 6};
Plane Surface(1) = {1};
Curve Loop(2) = {2, 3, 4, -7};
Plane Surface(2) = {2};

Transfinite Curve{1, 2, 3, 4, 5, 6, 7} = n + 1;
Transfinite Surface{1};
Transfinite Surface{2};

Physical Surface("left_block") = {1};
Physical Surface("right_block") = {2};
Physical Curve("interface") = {7};
Physical Curve("left_face") = {6};
Physical Curve("right_face") = {3};
Physical Curve("bottom_face") = {1, 2};
Physical Curve("top_face") = {4, 5};
Physical Point("origin") = {1};
Physical Point("far_corner") = {3};
