// libFuzzer target over the server's input path: framing (Framer, fed in chunks whose size the
// input chooses), JSON decoding, and the validation the server applies to each message's params
// (the proto-json field readers, poses, boxes, cameras, configuration overrides, trajectories).
// Everything must end in a message or a typed error: no crash, no sanitizer report, no exception
// other than ProtocolError escaping a reader.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "faep/proto/config_json.h"
#include "faep/proto/messages.h"
#include "faep/server/framer.h"

namespace {

using faep::proto::json;

void validate(const json& msg, const std::string& attachment) {
  namespace p = faep::proto;
  if (!msg.contains("params")) return;
  const json& params = msg["params"];
  auto guarded = [](auto&& f) {
    try {
      f();
    } catch (const p::ProtocolError& e) {
      (void)p::errorToJson(e.error).dump();
    }
  };
  guarded([&] { (void)p::getString(params, "params", "session"); });
  guarded([&] { (void)p::getNumber(params, "params", "stamp"); });
  guarded([&] { (void)p::getInt(params, "params", "width", 1, 8192); });
  guarded([&] { (void)p::getVec3(params, "params", "position"); });
  guarded([&] { (void)p::getPose(params, "params", "pose"); });
  guarded([&] { (void)p::getPose(params, "params", "body_to_camera"); });
  guarded([&] { (void)p::getBox(params, "params", "exploration_box"); });
  guarded([&] {
    if (p::has(params, "camera")) (void)p::getCamera(params["camera"], "params.camera");
  });
  guarded([&] { (void)p::getNumberOr(params, "params", "sample_rate_hz", 20.0); });
  if (p::has(params, "config") && params["config"].is_object()) {
    faep::service::RunConfig run;
    std::string why;
    if (p::applyConfigJson(params["config"], &run, &why)) (void)run.IsValid(&why);
  }
  if (p::has(params, "data") && params["data"].is_string()) {
    std::string bytes;
    (void)p::base64Decode(params["data"].get<std::string>(), &bytes);
  }
  guarded([&] {
    std::string why;
    (void)p::trajectoryFromJson(params, &why);
  });
  (void)attachment;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  // The first byte picks the read size (1..256 bytes per feed), as a socket would split the stream.
  const size_t chunk = static_cast<size_t>(data[0]) + 1;
  faep::server::Framer framer(4096, 1 << 16);
  std::vector<faep::server::FramerEvent> events;
  for (size_t i = 1; i < size && !framer.dead(); i += chunk) {
    framer.feed(reinterpret_cast<const char*>(data) + i, std::min(chunk, size - i), &events);
    for (auto& e : events) {
      if (e.kind == faep::server::FramerEvent::Kind::kMessage) {
        validate(e.message.msg, e.message.attachment);
        (void)e.message.msg.dump(-1, ' ', false, json::error_handler_t::replace);
      } else {
        (void)faep::proto::errorToJson(e.error).dump();
      }
    }
    events.clear();
  }
  return 0;
}
