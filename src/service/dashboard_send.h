// The dashboard's responses (private to dashboard*.cpp): JSON with no-store, and its pages
// with their Content-Security-Policy.
#pragma once

#include <httplib.h>

#include <nlohmann/json.hpp>
#include <string>

namespace p2cws::service::detail {

inline void SendJson(httplib::Response& res, const nlohmann::json& j, int status = 200) {
  res.status = status;
  res.set_content(j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                  "application/json");
  res.set_header("Cache-Control", "no-store");
}

// The pages themselves: scripts inline, nothing from elsewhere, never inside a frame (a page on
// another origin could otherwise overlay the editor and steer clicks). Media (the clips) only
// from the unit.
inline void SendPage(httplib::Response& res, const std::string& html) {
  res.set_header("Content-Security-Policy",
                 "default-src 'self'; script-src 'self' 'unsafe-inline'; style-src 'self' "
                 "'unsafe-inline'; img-src 'self' data:; media-src 'self'; frame-ancestors 'none'");
  res.set_content(html, "text/html; charset=utf-8");
}

}  // namespace p2cws::service::detail
