// Not an armsim plug-in: a shared library whose constructor writes a file the moment it is loaded
// (the path in ARMSIM_TEST_CONSTRUCTOR_FILE, else "constructor_ran" in the working directory).
// The tests name it in a scene's `plugins` to show that without the user's consent nothing of it
// runs: the file never appears.
#include <cstdio>
#include <cstdlib>

__attribute__((constructor)) static void write_marker() {
  const char* path = std::getenv("ARMSIM_TEST_CONSTRUCTOR_FILE");
  if (std::FILE* f = std::fopen(path ? path : "constructor_ran", "w")) {
    std::fputs("the library's constructor ran\n", f);
    std::fclose(f);
  }
}
