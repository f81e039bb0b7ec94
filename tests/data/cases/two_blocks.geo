// Two separate unit squares (not touching), for the floating-part error of `czfem check`. Units: m.
// Structured: each square is two triangles. Physical groups:
//   surfaces "held" (0 <= x <= 1) and "loose" (2 <= x <= 3)
//   curves   "held_left" (x = 0), "loose_right" (x = 3)
//   point    "held_origin" (0, 0)
// Mesh with: gmsh two_blocks.geo -2 -format msh41 -o two_blocks.msh
Point(1) = {0, 0, 0};
Point(2) = {1, 0, 0};
Point(3) = {1, 1, 0};
Point(4) = {0, 1, 0};
Point(5) = {2, 0, 0};
Point(6) = {3, 0, 0};
Point(7) = {3, 1, 0};
Point(8) = {2, 1, 0};
Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 1};
Line(5) = {5, 6};
Line(6) = {6, 7};
Line(7) = {7, 8};
Line(8) = {8, 5};
Curve Loop(1) = {1, 2, 3, 4};
Plane Surface(1) = {1};
Curve Loop(2) = {5, 6, 7, 8};
Plane Surface(2) = {2};
Transfinite Curve{1:8} = 2;
Transfinite Surface{1};
Transfinite Surface{2};
Physical Surface("held") = {1};
Physical Surface("loose") = {2};
Physical Curve("held_left") = {4};
Physical Curve("loose_right") = {6};
Physical Point("held_origin") = {1};
