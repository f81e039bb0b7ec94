// Brazilian disc, diameter 50 mm, centred at the origin. Units: m.
// Loading arcs (jaw contact) of half-angle 6 degrees at the poles.
// Physical groups:
//   surface "rock"                      the disc
//   curves  "top_jaw", "bottom_jaw"     loading arcs at y = +R and y = -R
//   curves  "free"                      the rest of the rim
//   points  "left", "right"             ends of the horizontal diameter
//   points  "top", "bottom"             poles (midpoints of the jaw arcs)
// Size parameter: h (element size, m); override with `gmsh -setnumber h H`.
If (!Exists(h))
  h = 1e-3;
EndIf
R = 25e-3;
a0 = 6 * Pi / 180;

Point(1) = {0, 0, 0, h};
Point(2) = {R, 0, 0, h};                          // right
Point(3) = {R * Sin(a0), R * Cos(a0), 0, h};      // top jaw, right end
Point(4) = {0, R, 0, h};                          // top pole
Point(5) = {-R * Sin(a0), R * Cos(a0), 0, h};     // top jaw, left end
Point(6) = {-R, 0, 0, h};                         // left
Point(7) = {-R * Sin(a0), -R * Cos(a0), 0, h};    // bottom jaw, left end
Point(8) = {0, -R, 0, h};                         // bottom pole
Point(9) = {R * Sin(a0), -R * Cos(a0), 0, h};     // bottom jaw, right end

Circle(1) = {2, 1, 3};
Circle(2) = {3, 1, 4};
Circle(3) = {4, 1, 5};
Circle(4) = {5, 1, 6};
Circle(5) = {6, 1, 7};
Circle(6) = {7, 1, 8};
Circle(7) = {8, 1, 9};
Circle(8) = {9, 1, 2};

Curve Loop(1) = {1, 2, 3, 4, 5, 6, 7, 8};
Plane Surface(1) = {1};

Physical Surface("rock") = {1};
Physical Curve("top_jaw") = {2, 3};
Physical Curve("bottom_jaw") = {6, 7};
Physical Curve("free") = {1, 4, 5, 8};
Physical Point("left") = {6};
Physical Point("right") = {2};
Physical Point("top") = {4};
Physical Point("bottom") = {8};
