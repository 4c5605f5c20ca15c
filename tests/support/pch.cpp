// The translation unit that builds the test binaries' precompiled header
// (tests/CMakeLists.txt, TENDON_TEST_PCH): GoogleTest, Eigen and the core.
