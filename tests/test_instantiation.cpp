// Explicit instantiation of every class template for float and double and
// N = 1..6, so that every member compiles, not only those a test calls.
#include <tendon/tendon.hpp>

template class tendon::TendonMap<1, float>;
template class tendon::TendonMap<2, float>;
template class tendon::TendonMap<3, float>;
template class tendon::TendonMap<4, float>;
template class tendon::TendonMap<5, float>;
template class tendon::TendonMap<6, float>;
template class tendon::TendonMap<1, double>;
template class tendon::TendonMap<2, double>;
template class tendon::TendonMap<3, double>;
template class tendon::TendonMap<4, double>;
template class tendon::TendonMap<5, double>;
template class tendon::TendonMap<6, double>;
