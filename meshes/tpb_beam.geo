// Three-point-bend beam, unnotched, FULL beam, mirror-symmetric structured mesh. Units: m.
// Span S = 0.2 m between the supports, total length L = 0.22 m, depth D = 0.05 m.
// The mid-span line x = L/2 is the ligament: the predefined crack path (czfem puts the
// interface elements there only). The mesh is transfinite (right-angled triangles of legs h),
// the right half the exact mirror image of the left half about x = L/2, every triangle
// counter-clockwise.
// Physical groups:
//   surfaces "left_half" (x <= L/2), "right_half" (x >= L/2)
//   curve    "ligament"        x = L/2, from (L/2, 0) to (L/2, D)
//   points   "support_left"    (0.01, 0)
//            "support_right"   (0.21, 0)
//            "load_point"      (0.11, D), top of the ligament
// Size parameter: h (element size, m); override with `gmsh -setnumber h H`.
// Divisions: round(0.01/h) over the overhangs, round(0.1/h) per half span, round(D/h) over the depth.
If (!Exists(h))
  h = 2.5e-3;
EndIf
L = 0.22;
S = 0.2;
D = 0.05;
a = (L - S) / 2;   // overhang beyond each support
xm = L / 2;        // mid-span, the ligament

Point(1) = {0, 0, 0, h};
Point(2) = {a, 0, 0, h};        // support_left
Point(3) = {xm, 0, 0, h};       // ligament bottom (CMOD)
Point(4) = {L - a, 0, 0, h};    // support_right
Point(5) = {L, 0, 0, h};
Point(6) = {L, D, 0, h};
Point(7) = {L - a, D, 0, h};
Point(8) = {xm, D, 0, h};       // load_point, ligament top
Point(9) = {a, D, 0, h};
Point(10) = {0, D, 0, h};

Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 5};
Line(5) = {6, 7};
Line(6) = {7, 8};
Line(7) = {8, 9};
Line(8) = {9, 10};
Line(9) = {10, 1};
Line(10) = {2, 9};
Line(11) = {3, 8};              // ligament, bottom to top
Line(12) = {4, 7};
Line(13) = {5, 6};

Curve Loop(1) = {1, 10, 8, 9};
Plane Surface(1) = {1};
Curve Loop(2) = {2, 11, 7, -10};
Plane Surface(2) = {2};
Curve Loop(3) = {3, 12, 6, -11};
Plane Surface(3) = {3};
Curve Loop(4) = {4, 13, 5, -12};
Plane Surface(4) = {4};

na = Round(a / h) + 1;
ns = Round((xm - a) / h) + 1;
nd = Round(D / h) + 1;
Transfinite Curve{1, 8, 4, 5} = na;
Transfinite Curve{2, 7, 3, 6} = ns;
Transfinite Curve{9, 10, 11, 12, 13} = nd;
// "Left" on the left half and "Right" on the right half (corners listed counter-clockwise)
// give diagonals that are mirror images of each other.
Transfinite Surface{1} = {1, 2, 9, 10} Left;
Transfinite Surface{2} = {2, 3, 8, 9} Left;
Transfinite Surface{3} = {3, 4, 7, 8} Right;
Transfinite Surface{4} = {4, 5, 6, 7} Right;

Physical Surface("left_half") = {1, 2};
Physical Surface("right_half") = {3, 4};
Physical Curve("ligament") = {11};
Physical Point("support_left") = {2};
Physical Point("support_right") = {4};
Physical Point("load_point") = {8};
