// Rectangular block 100 mm x 20 mm for the elastic compliance tests (unstructured triangles). Units: m.
// Physical groups:
//   surface "block"
//   curves  "bottom" (y = 0), "right" (x = Lx), "top" (y = Ly), "left" (x = 0)
//   points  "origin" (0, 0), "top_right" (Lx, Ly)
// Size parameter: h (element size, m); override with `gmsh -setnumber h H`.
If (!Exists(h))
  h = 2e-3;
EndIf
Lx = 0.1;
Ly = 0.02;

Point(1) = {0, 0, 0, h};
Point(2) = {Lx, 0, 0, h};
Point(3) = {Lx, Ly, 0, h};
Point(4) = {0, Ly, 0, h};

Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 1};

Curve Loop(1) = {1, 2, 3, 4};
Plane Surface(1) = {1};

Physical Surface("block") = {1};
Physical Curve("bottom") = {1};
Physical Curve("right") = {2};
Physical Curve("top") = {3};
Physical Curve("left") = {4};
Physical Point("origin") = {1};
Physical Point("top_right") = {3};
