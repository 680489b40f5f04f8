// The tinygltf implementation, compiled here with image decoding, image writing and external
// images compiled out (turnstyle only needs geometry; see gltf.cpp for why this matters).
// Debian's libtinygltf.so is built with stb_image and is deliberately not linked.
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
