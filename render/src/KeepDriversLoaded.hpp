#pragma once
// LeakSanitizer and Mesa's DRI drivers (address-sanitized builds only; nothing otherwise). Mesa unloads its
// driver (swrast_dri.so and the others) when the last display or window closes: eglTerminate, or GLX's
// display closing at glfwTerminate. Blocks the driver keeps from its static data then look leaked at exit,
// with an allocation stack in a library no longer mapped, which LeakSanitizer can neither name nor match
// to a suppression (llvmpipe, Mesa 22.3.6: two 56-byte callocs, every process that made a GL context).
// Called once a context exists, this keeps every loaded driver mapped to the end of the process, so that
// what it still holds is reachable and what it really leaks keeps a stack that names it.

#if defined(__SANITIZE_ADDRESS__)
#include <dlfcn.h>
#include <link.h>

#include <cstring>
#endif

namespace mpscave::render {

inline void keepGraphicsDriversLoaded() {
#if defined(__SANITIZE_ADDRESS__)
  dl_iterate_phdr(
      [](dl_phdr_info* info, std::size_t, void*) {
        const char* name = info->dlpi_name;
        const std::size_t length = name ? std::strlen(name) : 0;
        if (length > 7 && std::strcmp(name + length - 7, "_dri.so") == 0)
          dlopen(name, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);  // the handle is kept on purpose
        return 0;
      },
      nullptr);
#endif
}

}  // namespace mpscave::render
