#include <stdint.h>
#include <stdio.h>
int main(void) {
    static uint64_t v[7] = {0x1111111111111111ULL, 0x2222222222222222ULL, 0x3333333333333333ULL,
                            0x4444444444444444ULL, 0x5555555555555555ULL, 0x6666666666666666ULL, 0x7777777777777777ULL};
    static float f[16] = {1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16};
    uint64_t back[7];
    __asm__ volatile(
        "vmovups (%1), %%zmm0\n vmovups (%1), %%zmm16\n"
        "kmovq 0(%0), %%k1\n kmovq 8(%0), %%k2\n kmovq 16(%0), %%k3\n kmovq 24(%0), %%k4\n"
        "kmovq 32(%0), %%k5\n kmovq 40(%0), %%k6\n kmovq 48(%0), %%k7\n"
        "int3\n"
        "kmovq %%k1, 0(%2)\n kmovq %%k4, 8(%2)\n kmovq %%k7, 16(%2)\n"
        :: "r"(v), "r"(f), "r"(back) : "memory");
    printf("after the trap, the program reads k1 %016llx k4 %016llx k7 %016llx\n",
           (unsigned long long) back[0], (unsigned long long) back[1], (unsigned long long) back[2]);
    return 0;
}
