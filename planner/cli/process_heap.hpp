// Process-wide heap set-up for the command-line programs (never for a library or the plugin host).
#pragma once

namespace maam::cli {

//! Page faults are a large share of a one-shot run (on virtual machines especially): one heap for
//! all threads, reserved up front, kept across stages and backed by transparent huge pages.
//! A performance hint only: any step that fails leaves ordinary malloc behaviour. Call first in main.
void use_huge_page_heap();

}  // namespace maam::cli
