// An ITT collector that hands TBB's synchronisation notices to ThreadSanitizer (the tsan preset).
//
// Debian's libtbb is not built with TSan: where a worker takes a spawned task, or the caller of a
// parallel_for sees the last task finish, the atomics that order them run inside libtbb, unseen, so TSan
// reported the loop bodies' writes as racing with the caller's reads before and after the loop. TBB
// announces those points through the ITT API (Intel's tool interface): sync_releasing where a thread
// publishes (a spawn, a task's end), sync_acquired where one takes what was published (the end of a
// wait). libtbb loads the library named by INTEL_LIBITTNOTIFY64, with the groups in
// INTEL_ITTNOTIFY_GROUPS; the tsan test preset sets both (CMakePresets.json) and builds with
// TBB_USE_PROFILING_TOOLS=2, so that TBB's headers announce the task points too. Races between the
// loop bodies themselves still report.

#include <sanitizer/tsan_interface.h>

extern "C" {

// Its presence tells the ITT loader that the functions below are looked up by name.
__attribute__((visibility("default"))) const char* __itt_api_version() {
  return "mpscave itt-to-tsan";
}

__attribute__((visibility("default"))) void __itt_sync_releasing(void* address) {
  __tsan_release(address);
}

__attribute__((visibility("default"))) void __itt_sync_acquired(void* address) {
  __tsan_acquire(address);
}

}  // extern "C"
