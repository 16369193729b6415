// The inference limit: OpenCV DNN alone evaluating a given set of Taxi-v3 states
// (one-hot observations) in batches, as fast as it can, nothing else. The
// network is planned for the batch shape before timing, as rrcf does at load.
// Usage: rrcf_bench_inference MODEL.onnx STATES.txt [BATCH] [REPEATS]
//   STATES.txt: one state index per line. Prints the median seconds.
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/dnn.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <vector>

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: %s MODEL.onnx STATES.txt [BATCH] [REPEATS]\n", argv[0]);
        return 2;
    }
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
    std::vector<int> states;
    std::ifstream in(argv[2]);
    for (int s; in >> s;) states.push_back(s);
    const int batch = argc > 3 ? std::atoi(argv[3]) : 1024;
    const int repeats = argc > 4 ? std::atoi(argv[4]) : 7;
    const int width = 500;
    cv::dnn::Net net = cv::dnn::readNetFromONNX(argv[1]);
    const int rows = std::min<int>(batch, static_cast<int>(states.size()));
    cv::Mat warm = cv::Mat::zeros(rows, width, CV_32F);
    net.setInput(warm);
    net.forward();
    std::vector<double> times;
    long checksum = 0;  // keeps the argmax from being optimized away
    for (int r = 0; r < repeats; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        for (std::size_t first = 0; first < states.size(); first += batch) {
            const int n = static_cast<int>(std::min<std::size_t>(batch, states.size() - first));
            cv::Mat x = cv::Mat::zeros(n, width, CV_32F);
            for (int i = 0; i < n; ++i) x.at<float>(i, states[first + i]) = 1.0f;
            net.setInput(x);
            cv::Mat q = net.forward();
            for (int i = 0; i < n; ++i) {
                const float* row = q.ptr<float>(i);
                checksum += std::max_element(row, row + q.size[1]) - row;
            }
        }
        times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(times.begin(), times.end());
    std::printf("%.9f\n", times[times.size() / 2]);
    std::fprintf(stderr, "checksum %ld\n", checksum);
    return 0;
}
