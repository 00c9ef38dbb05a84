// What an NWB file says about its session and its objects: when the recording began, and ids.
#pragma once

#include <filesystem>
#include <string>

namespace df3d::exchange {

// A random UUID (version 4) in its usual text form, "1b4e28ba-2fa1-41d2-883f-0016d3cca427": NWB's
// object_id of every typed group and the file's identifier.
std::string NewUuid4();

// When the recording began, ISO 8601: the "started_at" text of <experiment>/capture.json (written
// by `df3d capture`) when it has one, else the time images/ (or, without it, the experiment folder)
// was last modified, in UTC. Throws InputError naming capture.json if it is not JSON or its
// started_at is not an ISO 8601 date and time.
std::string SessionStartTime(const std::filesystem::path& experiment);

}  // namespace df3d::exchange
