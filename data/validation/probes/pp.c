// Two threads pass one atomic back and forth (2×10⁶ round trips) and print the mean round
// trip: 80–115 ns when the VM's two vCPUs are near (the two-thread bench's fast mode), 340–390 ns
// when far (its slow mode); data/validation/README.md, "session 22".
//   gcc -O2 data/validation/probes/pp.c -o /tmp/pp -lpthread && /tmp/pp
#include <stdio.h>
#include <pthread.h>
#include <stdatomic.h>
#include <time.h>
#define N 2000000
_Atomic long flag __attribute__((aligned(128)));
void* other(void*_){ for(long i=0;i<N;i++){ while(atomic_load_explicit(&flag,memory_order_acquire)!=2*i+1); atomic_store_explicit(&flag,2*i+2,memory_order_release);} return 0;}
int main(){ pthread_t t; struct timespec a,b; pthread_create(&t,0,other,0);
clock_gettime(CLOCK_MONOTONIC,&a);
for(long i=0;i<N;i++){ atomic_store_explicit(&flag,2*i+1,memory_order_release); while(atomic_load_explicit(&flag,memory_order_acquire)!=2*i+2);} 
clock_gettime(CLOCK_MONOTONIC,&b); pthread_join(t,0);
printf("round trip %.1f ns\n", ((b.tv_sec-a.tv_sec)*1e9+(b.tv_nsec-a.tv_nsec))/N); }
