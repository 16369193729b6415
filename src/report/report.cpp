#include "rrcf/report.hpp"

namespace rrcf {

std::string write_report(ReportFormat format, const ReportInput& in) {
    switch (format) {
        case ReportFormat::json: return json_report(in);
        case ReportFormat::csv: return csv_report(in);
        case ReportFormat::text: return text_report(in);
    }
    return {};
}

}  // namespace rrcf
