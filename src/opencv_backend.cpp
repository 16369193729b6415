// OpenCV DNN as the ONNX runtime (Debian's libopencv-dnn-dev; ONNX Runtime is
// not packaged). Its log output is silenced: rrcf reports errors itself.
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/dnn.hpp>

#include <regex>

#include "rrcf/error.hpp"
#include "rrcf/inference.hpp"

namespace rrcf {

namespace {

std::string first_line(const std::string& s) {
    std::string line = s.substr(0, s.find('\n'));
    return line.size() > 300 ? line.substr(0, 300) + "..." : line;
}

class OpenCvBackend final : public InferenceBackend {
public:
    OpenCvBackend(const std::string& path, std::string input, std::string output, bool only_output)
        : path_(path), input_(std::move(input)), output_(only_output ? std::string() : std::move(output)) {
        cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
        try {
            net_ = cv::dnn::readNetFromONNX(path);
            net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
            net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
        } catch (const cv::Exception& e) {
            const std::string msg = e.what();
            std::smatch m;
            if (std::regex_search(msg, m, std::regex(R"(Can't create layer \"([^\"]*)\" of type \"([^\"]*)\")")))
                throw Error(path, "OpenCV DNN does not support operator " + m[2].str() + " (node " + m[1].str() + ")",
                            "re-export with supported operators, or fold it into others");
            throw Error(path, "OpenCV DNN cannot import the model: " + first_line(e.err),
                        "check the model opens in onnx.checker and uses standard operators");
        }
    }

    Tensor run(const float* input, std::size_t rows, std::size_t width) override {
        try {
            const int dims[2] = {static_cast<int>(rows), static_cast<int>(width)};
            const cv::Mat blob(2, dims, CV_32F, const_cast<float*>(input));
            net_.setInput(blob, input_);
            cv::Mat out = output_.empty() ? net_.forward() : net_.forward(output_);
            if (out.type() != CV_32F) out.convertTo(out, CV_32F);
            if (!out.isContinuous()) out = out.clone();
            Tensor t;
            for (int i = 0; i < out.dims; ++i) t.shape.push_back(out.size[i]);
            t.data.assign(out.ptr<float>(), out.ptr<float>() + out.total());
            return t;
        } catch (const cv::Exception& e) {
            throw Error(path_, "OpenCV DNN failed to run the model: " + first_line(e.err),
                        "check the input size and the encoding");
        }
    }

private:
    std::string path_, input_, output_;
    cv::dnn::Net net_;
};

}  // namespace

std::unique_ptr<InferenceBackend> open_opencv_backend(const std::string& path, const std::string& input,
                                                      const std::string& output, bool only_output) {
    return std::make_unique<OpenCvBackend>(path, input, output, only_output);
}

}  // namespace rrcf
