// The process's heap as sbv runs it: freed memory kept for the next block,
// and first touched in 2 MiB pages where the kernel gives them. Called once
// at the start of a program (sbv's main, the benchmarks), before threads.
#pragma once

namespace sbv {

// Freed memory stays with the process for the next frame and render: every
// block from one heap, never trimmed (heap.cpp says why and what it costs).
void keep_freed_memory();

// The heap grown once, marked for transparent huge pages and freed back to
// its top, so that later blocks are carved from 2 MiB pages (heap.cpp).
// Call after keep_freed_memory (the heap must not be trimmed).
void back_heap_with_huge_pages();

}  // namespace sbv
