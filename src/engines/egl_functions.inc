// The EGL functions the offscreen renderer calls (engines/mujoco_library.hpp):
// one CONTRAIL_EGL_FUNCTION(name) line each. Extensions and GL functions come
// from eglGetProcAddress.
CONTRAIL_EGL_FUNCTION(eglGetError)
CONTRAIL_EGL_FUNCTION(eglQueryString)
CONTRAIL_EGL_FUNCTION(eglGetProcAddress)
CONTRAIL_EGL_FUNCTION(eglGetDisplay)
CONTRAIL_EGL_FUNCTION(eglInitialize)
CONTRAIL_EGL_FUNCTION(eglTerminate)
CONTRAIL_EGL_FUNCTION(eglBindAPI)
CONTRAIL_EGL_FUNCTION(eglChooseConfig)
CONTRAIL_EGL_FUNCTION(eglCreateContext)
CONTRAIL_EGL_FUNCTION(eglDestroyContext)
CONTRAIL_EGL_FUNCTION(eglMakeCurrent)
CONTRAIL_EGL_FUNCTION(eglGetCurrentContext)
