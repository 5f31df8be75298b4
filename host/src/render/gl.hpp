// render/gl.hpp - the OpenGL 3.3 core API. The functions come straight from
// libOpenGL (glvnd), which dispatches to whichever context is current, EGL
// (headless) or GLX (a GLFW window): no loader is needed.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>
