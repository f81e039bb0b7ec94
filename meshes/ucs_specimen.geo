// Uniaxial compression specimen, 50 mm wide x 100 mm high, lower-left corner at the origin. Units: m.
// Physical groups:
//   surface "rock"                     the specimen
//   curves  "bottom", "top"            platen contacts at y = 0 and y = 0.1
//   curves  "left", "right"            lateral faces (each split at mid-height)
//   points  "left_mid", "right_mid"    mid-height points of the lateral faces
//   point   "bottom_centre"            centre of the bottom face
// Size parameter: h (element size, m); override with `gmsh -setnumber h H`.
If (!Exists(h))
  h = 2.5e-3;
EndIf
W = 50e-3;
H = 100e-3;

Point(1) = {0, 0, 0, h};
Point(2) = {W / 2, 0, 0, h};
Point(3) = {W, 0, 0, h};
Point(4) = {W, H / 2, 0, h};
Point(5) = {W, H, 0, h};
Point(6) = {0, H, 0, h};
Point(7) = {0, H / 2, 0, h};

Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 5};
Line(5) = {5, 6};
Line(6) = {6, 7};
Line(7) = {7, 1};

Curve Loop(1) = {1, 2, 3, 4, 5, 6, 7};
Plane Surface(1) = {1};

Physical Surface("rock") = {1};
Physical Curve("bottom") = {1, 2};
Physical Curve("top") = {5};
Physical Curve("right") = {3, 4};
Physical Curve("left") = {6, 7};
Physical Point("left_mid") = {7};
Physical Point("right_mid") = {4};
Physical Point("bottom_centre") = {2};
