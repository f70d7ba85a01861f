// PortAudio loaded when a live command first uses it (issue 13, start-up): linking it would
// load it, ALSA, JACK and their dependencies (five more shared objects and their relocations)
// into every run, also the file commands that never open a device. These definitions stand in
// for PortAudio's own (live.cpp calls them as usual) and forward to libportaudio.so.2, opened
// with dlopen on the first call. If it cannot be opened, Pa_Initialize fails and
// Pa_GetErrorText says why; the other functions are called only after Pa_Initialize succeeded.
#include <dlfcn.h>
#include <portaudio.h>

#include <string>

namespace {

struct Library {
  void* handle = nullptr;
  std::string error;
#define ARGONAUT_PA_FN(name) decltype(&::name) name = nullptr;
#define ARGONAUT_PA_ALL                                                                          \
  ARGONAUT_PA_FN(Pa_Initialize)                                                                  \
  ARGONAUT_PA_FN(Pa_Terminate)                                                                   \
  ARGONAUT_PA_FN(Pa_GetErrorText)                                                                \
  ARGONAUT_PA_FN(Pa_GetDeviceCount)                                                              \
  ARGONAUT_PA_FN(Pa_GetDefaultInputDevice)                                                       \
  ARGONAUT_PA_FN(Pa_GetDefaultOutputDevice)                                                      \
  ARGONAUT_PA_FN(Pa_GetDeviceInfo)                                                               \
  ARGONAUT_PA_FN(Pa_GetHostApiInfo)                                                              \
  ARGONAUT_PA_FN(Pa_OpenStream)                                                                  \
  ARGONAUT_PA_FN(Pa_StartStream)                                                                 \
  ARGONAUT_PA_FN(Pa_StopStream)                                                                  \
  ARGONAUT_PA_FN(Pa_AbortStream)                                                                 \
  ARGONAUT_PA_FN(Pa_CloseStream)                                                                 \
  ARGONAUT_PA_FN(Pa_IsStreamActive)                                                              \
  ARGONAUT_PA_FN(Pa_GetStreamInfo)                                                               \
  ARGONAUT_PA_FN(Pa_GetStreamTime)
  ARGONAUT_PA_ALL
#undef ARGONAUT_PA_FN

  Library() {
    handle = dlopen("libportaudio.so.2", RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = dlerror();
      error = std::string("cannot load libportaudio.so.2 (") + (why ? why : "unknown") + ")";
      return;
    }
#define ARGONAUT_PA_FN(name)                                          \
  name = reinterpret_cast<decltype(&::name)>(dlsym(handle, #name)); \
  if (!name && error.empty()) error = "libportaudio.so.2 lacks " #name;
    ARGONAUT_PA_ALL
#undef ARGONAUT_PA_FN
  }
  [[nodiscard]] bool ok() const noexcept { return handle && error.empty(); }
};

// Opened once, on first use (thread-safe static initialisation), never closed: PortAudio's
// host APIs may leave threads or handlers behind that still point into it.
Library& library() {
  static Library lib;
  return lib;
}

}  // namespace

extern "C" {

PaError Pa_Initialize(void) {
  Library& lib = library();
  return lib.ok() ? lib.Pa_Initialize() : paNotInitialized;
}
PaError Pa_Terminate(void) {
  Library& lib = library();
  return lib.ok() ? lib.Pa_Terminate() : paNotInitialized;
}
const char* Pa_GetErrorText(PaError error_code) {
  Library& lib = library();
  return lib.ok() ? lib.Pa_GetErrorText(error_code) : lib.error.c_str();
}
PaDeviceIndex Pa_GetDeviceCount(void) { return library().Pa_GetDeviceCount(); }
PaDeviceIndex Pa_GetDefaultInputDevice(void) { return library().Pa_GetDefaultInputDevice(); }
PaDeviceIndex Pa_GetDefaultOutputDevice(void) { return library().Pa_GetDefaultOutputDevice(); }
const PaDeviceInfo* Pa_GetDeviceInfo(PaDeviceIndex device) {
  return library().Pa_GetDeviceInfo(device);
}
const PaHostApiInfo* Pa_GetHostApiInfo(PaHostApiIndex host_api) {
  return library().Pa_GetHostApiInfo(host_api);
}
PaError Pa_OpenStream(PaStream** stream, const PaStreamParameters* input_parameters,
                      const PaStreamParameters* output_parameters, double sample_rate,
                      unsigned long frames_per_buffer, PaStreamFlags stream_flags,
                      PaStreamCallback* stream_callback, void* user_data) {
  return library().Pa_OpenStream(stream, input_parameters, output_parameters, sample_rate,
                                 frames_per_buffer, stream_flags, stream_callback, user_data);
}
PaError Pa_StartStream(PaStream* stream) { return library().Pa_StartStream(stream); }
PaError Pa_StopStream(PaStream* stream) { return library().Pa_StopStream(stream); }
PaError Pa_AbortStream(PaStream* stream) { return library().Pa_AbortStream(stream); }
PaError Pa_CloseStream(PaStream* stream) { return library().Pa_CloseStream(stream); }
PaError Pa_IsStreamActive(PaStream* stream) { return library().Pa_IsStreamActive(stream); }
const PaStreamInfo* Pa_GetStreamInfo(PaStream* stream) {
  return library().Pa_GetStreamInfo(stream);
}
PaTime Pa_GetStreamTime(PaStream* stream) { return library().Pa_GetStreamTime(stream); }

}  // extern "C"
