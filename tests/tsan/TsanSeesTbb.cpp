// Checks of the tsan preset itself (tests/tsan/CMakeLists.txt): with IttToTsan.cpp loaded into libtbb,
// a parallel loop whose bodies write disjoint elements, read by the caller after the loop, reports
// nothing (`ordered`), and bodies that all add to one variable report a race (`racing`). Each run
// checks that two threads did take part; with one only, neither check would say anything.
#include <tbb/parallel_for.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

int main(int argc, char** argv) {
  const bool racing = argc > 1 && std::strcmp(argv[1], "racing") == 0;
  constexpr int kItems = 64;
  std::vector<long> value(kItems, 0);
  long shared = 0;
  std::mutex threadsMutex;
  std::set<std::thread::id> threads;
  tbb::parallel_for(0, kItems, [&](int i) {
    {
      std::lock_guard<std::mutex> lock(threadsMutex);
      threads.insert(std::this_thread::get_id());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));  // long enough for a worker to steal
    value[static_cast<std::size_t>(i)] = i;
    if (racing) shared += i;
  });
  long sum = 0;
  for (long v : value) sum += v;
  std::printf("%zu threads, sum %ld, shared %ld\n", threads.size(), sum, shared);
  if (threads.size() < 2) {
    std::fprintf(stderr, "only one thread ran the loop: nothing was checked\n");
    return 1;
  }
  return sum == kItems * (kItems - 1) / 2 ? 0 : 1;
}
