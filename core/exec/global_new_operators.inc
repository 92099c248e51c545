// The full set of replaceable global allocation functions, defined once for both providers
// (global_arena.cpp, alloc_counter.cpp). Include at file scope after defining, in namespace
// gatsbi::exec::detail, allocate(n, align), allocateOrThrow(n, align) and release(p).
// NOLINTBEGIN
void* operator new(std::size_t n) { return gatsbi::exec::detail::allocateOrThrow(n, alignof(std::max_align_t)); }
void* operator new[](std::size_t n) { return gatsbi::exec::detail::allocateOrThrow(n, alignof(std::max_align_t)); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return gatsbi::exec::detail::allocate(n, alignof(std::max_align_t)); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return gatsbi::exec::detail::allocate(n, alignof(std::max_align_t)); }
void* operator new(std::size_t n, std::align_val_t a) { return gatsbi::exec::detail::allocateOrThrow(n, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return gatsbi::exec::detail::allocateOrThrow(n, static_cast<std::size_t>(a)); }
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept { return gatsbi::exec::detail::allocate(n, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept { return gatsbi::exec::detail::allocate(n, static_cast<std::size_t>(a)); }
void operator delete(void* p) noexcept { gatsbi::exec::detail::release(p); }
void operator delete[](void* p) noexcept { gatsbi::exec::detail::release(p); }
void operator delete(void* p, std::size_t) noexcept { gatsbi::exec::detail::release(p); }
void operator delete[](void* p, std::size_t) noexcept { gatsbi::exec::detail::release(p); }
void operator delete(void* p, std::align_val_t) noexcept { gatsbi::exec::detail::release(p); }
void operator delete[](void* p, std::align_val_t) noexcept { gatsbi::exec::detail::release(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { gatsbi::exec::detail::release(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { gatsbi::exec::detail::release(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { gatsbi::exec::detail::release(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { gatsbi::exec::detail::release(p); }
// NOLINTEND
