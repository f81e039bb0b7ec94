// Bar in uniaxial tension with one predefined crack across its mid-length. Units: m.
// Structured (transfinite) mesh of nx x ny cells, each split into two triangles.
// Physical groups:
//   surfaces "left_part" (x <= L/2), "right_part" (x >= L/2)
//   curves   "crack" (x = L/2), "left_end" (x = 0), "right_end" (x = L), "sides" (y = 0 and y = H)
//   point    "origin" (0, 0)
// Parameters (override with `gmsh -setnumber NAME VALUE`): L (length), H (height), h (element size).
If (!Exists(L))
  L = 0.2;
EndIf
If (!Exists(H))
  H = 0.02;
EndIf
If (!Exists(h))
  h = 0.01;
EndIf
nx = Ceil(L / 2 / h);
ny = Ceil(H / h);

Point(1) = {0, 0, 0};
Point(2) = {L / 2, 0, 0};
Point(3) = {L, 0, 0};
Point(4) = {L, H, 0};
Point(5) = {L / 2, H, 0};
Point(6) = {0, H, 0};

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
Transfinite Curve{1, 2, 4, 5} = nx + 1;
Transfinite Curve{3, 6, 7} = ny + 1;
Transfinite Surface{1};
Transfinite Surface{2};

Physical Surface("left_part") = {1};
Physical Surface("right_part") = {2};
Physical Curve("crack") = {7};
Physical Curve("left_end") = {6};
Physical Curve("right_end") = {3};
Physical Curve("sides") = {1, 2, 4, 5};
Physical Point("origin") = {1};
