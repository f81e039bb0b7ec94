// Two unit squares sharing the edge x = 1, for single-interface law checks. Units: m.
// Structured (transfinite) mesh: each square is split into n x n cells of two triangles, n = Round(1/h).
// Physical groups:
//   surfaces "left_block" (0 <= x <= 1), "right_block" (1 <= x <= 2)
//   curve    "interface"   the shared edge x = 1 (insert interfaces here only)
//   curves   "left_face" (x = 0), "right_face" (x = 2), "bottom_face", "top_face"
//   points   "origin" (0,0), "far_corner" (2,0)
// Size parameter: h (m); override with `gmsh -setnumber h H`.
If (!Exists(h))
  h = 1;
EndIf
n = Round(1 / h);
If (n < 1)
  n = 1;
EndIf

Point(1) = {0, 0, 0};
Point(2) = {1, 0, 0};
Point(3) = {2, 0, 0};
Point(4) = {2, 1, 0};
Point(5) = {1, 1, 0};
Point(6) = {0, 1, 0};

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
