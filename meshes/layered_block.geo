// Block in tension crossed by four parallel weak planes (layering), for multi-crack path following. Units: m.
// Structured mesh; the planes are at x = L/5, 2L/5, 3L/5, 4L/5.
// Physical groups:
//   surface  "block"
//   curves   "plane1" … "plane4" (the weak planes), "left_end" (x = 0), "right_end" (x = L)
//   point    "origin" (0, 0)
// Parameters: L (length), H (height), h (element size).
If (!Exists(L))
  L = 0.1;
EndIf
If (!Exists(H))
  H = 0.02;
EndIf
If (!Exists(h))
  h = 0.005;
EndIf
nx = Ceil(L / 5 / h);
ny = Ceil(H / h);

For i In {0:5}
  Point(1 + i) = {i * L / 5, 0, 0};
  Point(11 + i) = {i * L / 5, H, 0};
EndFor
For i In {0:4}
  Line(1 + i) = {1 + i, 2 + i};          // bottom
  Line(11 + i) = {12 + i, 11 + i};       // top (right to left)
EndFor
For i In {0:5}
  Line(21 + i) = {1 + i, 11 + i};        // verticals
EndFor
For i In {0:4}
  Curve Loop(1 + i) = {1 + i, 22 + i, 11 + i, -(21 + i)};
  Plane Surface(1 + i) = {1 + i};
  Transfinite Surface{1 + i};
EndFor
Transfinite Curve{1:5, 11:15} = nx + 1;
Transfinite Curve{21:26} = ny + 1;

Physical Surface("block") = {1:5};
Physical Curve("plane1") = {22};
Physical Curve("plane2") = {23};
Physical Curve("plane3") = {24};
Physical Curve("plane4") = {25};
Physical Curve("left_end") = {21};
Physical Curve("right_end") = {26};
Physical Point("origin") = {1};
