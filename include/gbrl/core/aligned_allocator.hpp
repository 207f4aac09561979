#pragma once
// A std::allocator that aligns every block to a cache line, for arrays the vectorised code loads in
// whole 64-byte registers: a 16-float row that starts inside a cache line spans two, and where the
// block lands inside a line otherwise depends on the heap's history (so the same code could run at
// two speeds in two programs).

#include <cstddef>
#include <new>

namespace gbrl::detail {

template <class T, std::size_t Alignment = 64> struct aligned_allocator {
    static_assert(Alignment >= alignof(T) && (Alignment & (Alignment - 1)) == 0, "alignment must be a power of 2");
    using value_type = T;

    aligned_allocator() = default;
    template <class U> constexpr aligned_allocator(const aligned_allocator<U, Alignment>&) noexcept {}
    template <class U> struct rebind { using other = aligned_allocator<U, Alignment>; };

    [[nodiscard]] T* allocate(std::size_t n) {
        if (n > static_cast<std::size_t>(-1) / sizeof(T)) throw std::bad_array_new_length();
        return static_cast<T*>(::operator new (n * sizeof(T), std::align_val_t{Alignment}));
    }
    void deallocate(T* p, std::size_t) noexcept { ::operator delete (p, std::align_val_t{Alignment}); }

    template <class U> friend bool operator==(const aligned_allocator&, const aligned_allocator<U, Alignment>&) {
        return true;
    }
};

} // namespace gbrl::detail
