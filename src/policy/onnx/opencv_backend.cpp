// OpenCV DNN as the ONNX runtime (Debian's libopencv-dnn-dev; ONNX Runtime is
// not packaged). Its log output is silenced: rrcf reports errors itself.
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/dnn.hpp>

#include <fstream>
#include <iterator>
#include <map>
#include <regex>

#include "rrcf/error.hpp"
#include "rrcf/inference.hpp"

namespace rrcf {

namespace {

std::string first_line(const std::string& s) {
    std::string line = s.substr(0, s.find('\n'));
    return line.size() > 300 ? line.substr(0, 300) + "..." : line;
}

// OpenCV re-plans a network whenever the batch shape changes, which costs
// milliseconds; so batches are padded to a power of two and each padded shape
// gets a network of its own, planned once.
class OpenCvBackend final : public InferenceBackend {
public:
    OpenCvBackend(const std::string& path, std::string input, std::string output, bool only_output)
        : path_(path), input_(std::move(input)), output_(only_output ? std::string() : std::move(output)) {
        cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
        std::ifstream in(path, std::ios::binary);
        model_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
        net_for(1);  // imports now, so import errors come at load
    }

    std::unique_ptr<InferenceBackend> copy() const override {
        auto other = std::unique_ptr<OpenCvBackend>(new OpenCvBackend(*this, Copy{}));
        other->net_for(1);
        return other;
    }

    Tensor run(const float* input, std::size_t rows, std::size_t width) override {
        std::size_t padded = 1;
        while (padded < rows) padded *= 2;
        cv::dnn::Net& net = net_for(padded);
        try {
            padded_.resize(padded * width);
            std::copy(input, input + rows * width, padded_.begin());
            std::fill(padded_.begin() + static_cast<std::ptrdiff_t>(rows * width), padded_.end(), 0.0f);
            const int dims[2] = {static_cast<int>(padded), static_cast<int>(width)};
            const cv::Mat blob(2, dims, CV_32F, padded_.data());
            net.setInput(blob, input_);
            cv::Mat out = output_.empty() ? net.forward() : net.forward(output_);
            if (out.type() != CV_32F) out.convertTo(out, CV_32F);
            if (!out.isContinuous()) out = out.clone();
            Tensor t;
            for (int i = 0; i < out.dims; ++i) t.shape.push_back(out.size[i]);
            if (!t.shape.empty() && static_cast<std::size_t>(t.shape[0]) == padded) t.shape[0] = static_cast<int>(rows);
            const std::size_t per_row = padded ? out.total() / padded : 0;
            t.data.assign(out.ptr<float>(), out.ptr<float>() + rows * per_row);
            return t;
        } catch (const cv::Exception& e) {
            throw Error(path_, "OpenCV DNN failed to run the model: " + first_line(e.err),
                        "check the input size and the encoding");
        }
    }

private:
    struct Copy {};
    OpenCvBackend(const OpenCvBackend& from, Copy)
        : path_(from.path_), input_(from.input_), output_(from.output_), model_(from.model_) {}

    cv::dnn::Net& net_for(std::size_t rows) {
        auto it = nets_.find(rows);
        if (it != nets_.end()) return it->second;
        cv::dnn::Net net;
        try {
            net = cv::dnn::readNetFromONNX(model_.data(), model_.size());
            net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
            net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
        } catch (const cv::Exception& e) {
            const std::string msg = e.what();
            std::smatch m;
            if (std::regex_search(msg, m, std::regex(R"(Can't create layer \"([^\"]*)\" of type \"([^\"]*)\")")))
                throw Error(path_, "OpenCV DNN does not support operator " + m[2].str() + " (node " + m[1].str() + ")",
                            "re-export with supported operators, or fold it into others");
            throw Error(path_, "OpenCV DNN cannot import the model: " + first_line(e.err),
                        "check the model opens in onnx.checker and uses standard operators");
        }
        return nets_.emplace(rows, std::move(net)).first->second;
    }

    std::string path_, input_, output_;
    std::vector<char> model_;
    std::map<std::size_t, cv::dnn::Net> nets_;  // by padded batch rows
    std::vector<float> padded_;
};

}  // namespace

std::unique_ptr<InferenceBackend> open_opencv_backend(const std::string& path, const std::string& input,
                                                      const std::string& output, bool only_output,
                                                      unsigned runs_at_once) {
    // Several runs at once: each on its caller's thread only, since OpenCV's own
    // threads would compete with the other runs (measured: two one-thread runs
    // at once do 1.6x the work of one run on OpenCV's threads). Set here, before
    // any run: changing it while a run is under way is not safe.
    if (runs_at_once > 1) cv::setNumThreads(1);
    return std::make_unique<OpenCvBackend>(path, input, output, only_output);
}

}  // namespace rrcf
