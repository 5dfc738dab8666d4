#include "divsnav/log/jpeg_encoder.h"

#include <turbojpeg.h>

#include "divsnav/log/base64.h"

namespace divsnav::log {

JpegEncoder::~JpegEncoder() {
  if (handle_ != nullptr) {
    tjDestroy(handle_);
  }
}

bool JpegEncoder::encode(const std::uint8_t* pixels, int width, int height, int quality,
                         std::string& base64_out) {
  if (handle_ == nullptr) {
    handle_ = tjInitCompress();
    if (handle_ == nullptr) {
      return false;
    }
  }
  unsigned char* jpeg = nullptr;
  unsigned long size = 0;  // NOLINT(google-runtime-int): turbojpeg's type
  if (tjCompress2(handle_, pixels, width, width, height, TJPF_GRAY, &jpeg, &size, TJSAMP_GRAY,
                  quality, TJFLAG_FASTDCT) != 0) {
    tjFree(jpeg);
    return false;
  }
  base64_out = encodeBase64(jpeg, size);
  tjFree(jpeg);
  return true;
}

}  // namespace divsnav::log
