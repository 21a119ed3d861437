#include "study/spec_blocks.h"

namespace scaratune {

using nlohmann::json;

void ReadLog(const JsonReader& r, const json& j, const std::string& p, const Study& study, LogOptions* log) {
  r.CheckObject(j, p, {"rate", "dq"});
  if (!JsonReader::Has(j, "rate")) r.Fail(p + "/rate", "missing; expected the log's samples per second, a positive number");
  log->rate = r.Number(j["rate"], p + "/rate");
  if (JsonReader::Has(j, "dq")) {
    if (!j["dq"].is_boolean()) r.Expected(p + "/dq", j["dq"], "true or false");
    log->dq = j["dq"].get<bool>();
  }
  CheckOptions(r, *log, j, p);
  CheckRules(r, [&](const OptionsCheck& c) { return LogRules(*log, study.scenarios, c); }, j, p);
}

json LogJson(const LogOptions& log) { return json{{"rate", log.rate}, {"dq", log.dq}}; }

}  // namespace scaratune
