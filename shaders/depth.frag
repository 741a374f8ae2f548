#version 450 core
// Depth only: the sun's shadow map and the water's back faces.
void main() {}
