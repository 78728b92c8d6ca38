//! The swarm's iceoryx2 service type: iceoryx2's `ipc::Service` with a futex, not a Unix
//! datagram socket, to wake a waiting listener.
//!
//! Every tick of the lock step wakes each agent once and the world once per agent
//! (docs/benchmarks/history.md, "A futex to wake a process"). iceoryx2 0.10's inter-process event wakes
//! through a Unix datagram socket: a wait costs two `recvfrom`, four `fcntl` and a
//! `setsockopt` (its timeout), a wake one `sendto` and the socket's buffers. Its semaphore
//! event does no better where it matters: its timed wait polls (`sched_yield`, then sleeps)
//! and burns the cores of a swarm that waits. Here a listener sleeps in one `futex` wait
//! with its timeout, and a notifier wakes it with one `futex` wake only when it sleeps.
//!
//! The futex word lives in the event's management segment, which iceoryx2 keeps in shared
//! memory for each listener (beside the bit set of pending event ids); it is not
//! process-private, so a wake reaches a waiter of another process. The word holds
//! [`IDLE`], [`TRIGGERED`] (a notification not yet consumed) or [`SLEEPING`] (the listener
//! is, or is about to be, in its futex wait): a notifier that finds it [`SLEEPING`] wakes
//! it; one that finds [`IDLE`] leaves a [`TRIGGERED`] that the listener sees before it
//! would sleep. iceoryx2 marks the event id in the bit set before it triggers, so a
//! listener that consumes the word sees every id notified before it.

// iceoryx2's concept traits are unsafe to implement, and the word is reached through a
// pointer into the shared segment: this module is the one place of the swarm that needs it.
#![allow(unsafe_code)]

use core::fmt::Debug;
use core::mem::MaybeUninit;
use core::ptr::NonNull;
use core::sync::atomic::{AtomicU32, Ordering};
use core::time::Duration;
use std::time::Instant;

use iceoryx2::prelude::ZeroCopySend;
use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_bb_lock_free::mpmc::counting_bit_set::RelocatableCountingBitSet;
use iceoryx2_bb_system_types::file_name::FileName;
use iceoryx2_bb_system_types::path::Path;
use iceoryx2_cal::dynamic_storage::{self, DynamicStorage};
use iceoryx2_cal::event::common::EventImpl;
use iceoryx2_cal::event::event_state::EventState;
use iceoryx2_cal::event::trigger::{Configuration, HandlerInterface, State, WaiterInterface};
use iceoryx2_cal::event::{
    ListenerCreateError, ListenerWaitError, NotifierNotifyError, NotifierOpenError,
};
use iceoryx2_cal::named_concept::{NamedConceptPathHintRemoveError, NamedConceptRemoveError};
use iceoryx2_cal::shm_allocator::bump_allocator::BumpAllocator;
use iceoryx2_cal::shm_allocator::pool_allocator::PoolAllocator;
use iceoryx2_cal::*;
use rustix::io::Errno;
use rustix::thread::futex;

/// No notification pending, the listener awake.
pub const IDLE: u32 = 0;
/// A notification not yet consumed by the listener.
pub const TRIGGERED: u32 = 1;
/// The listener sleeps (or is about to) in its futex wait: a notifier must wake it.
pub const SLEEPING: u32 = 2;

/// The futex word, in the shared management segment of one listener.
#[derive(Debug)]
#[repr(C)]
pub struct FutexWord {
    word: AtomicU32,
}

// SAFETY: one `u32` (an atomic) with `repr(C)`: the same layout in every process, no
// pointer.
unsafe impl ZeroCopySend for FutexWord {}

/// A notifier's side: wakes the listener whose word it opened.
#[derive(Debug)]
pub struct FutexNotifier<E, Storage> {
    /// Points into the management segment, which the iceoryx2 notifier holding this
    /// maps for as long as it lives.
    word: NonNull<AtomicU32>,
    _marker: core::marker::PhantomData<(E, Storage)>,
}

/// A listener's side: waits on its own word.
#[derive(Debug)]
pub struct FutexWaiter<E, Storage> {
    /// Points into the management segment, which the iceoryx2 listener holding this
    /// owns for as long as it lives.
    word: NonNull<AtomicU32>,
    _marker: core::marker::PhantomData<(E, Storage)>,
}

// SAFETY: the word is an atomic in shared memory, meant to be touched by many threads
// and processes at once.
unsafe impl<E, S> Send for FutexNotifier<E, S> {}
unsafe impl<E, S> Sync for FutexNotifier<E, S> {}
unsafe impl<E, S> Send for FutexWaiter<E, S> {}
unsafe impl<E, S> Sync for FutexWaiter<E, S> {}

impl<E, S> Abandonable for FutexNotifier<E, S> {
    // Nothing of its own to release: the segment belongs to the iceoryx2 port.
    unsafe fn abandon_in_place(_this: NonNull<Self>) {}
}

impl<E, S> Abandonable for FutexWaiter<E, S> {
    unsafe fn abandon_in_place(_this: NonNull<Self>) {}
}

impl<E, S> FutexNotifier<E, S> {
    fn word(&self) -> &AtomicU32 {
        // SAFETY: see the field: the segment outlives this handle.
        unsafe { self.word.as_ref() }
    }
}

impl<E, S> FutexWaiter<E, S> {
    fn word(&self) -> &AtomicU32 {
        // SAFETY: see the field.
        unsafe { self.word.as_ref() }
    }

    /// Waits until triggered or, with `timeout`, until it has passed; consumes the
    /// trigger. A wait cut short by a signal is reported as such (callers look again).
    fn wait(&self, timeout: Option<Duration>) -> Result<(), ListenerWaitError> {
        let word = self.word();
        let deadline = timeout.map(|t| Instant::now() + t);
        loop {
            // Triggered before it slept: consumed. Otherwise the word says SLEEPING now (it
            // was IDLE; every wait leaves it IDLE) and a notifier will wake it.
            if let Err(TRIGGERED) =
                word.compare_exchange(IDLE, SLEEPING, Ordering::SeqCst, Ordering::SeqCst)
            {
                word.store(IDLE, Ordering::SeqCst);
                return Ok(());
            }
            let left = match deadline {
                None => None,
                Some(d) => match d.checked_duration_since(Instant::now()) {
                    Some(left) if !left.is_zero() => Some(left),
                    // Timed out (a trigger that came meanwhile left its ids in the bit set,
                    // which the caller drains next).
                    _ => {
                        word.store(IDLE, Ordering::SeqCst);
                        return Ok(());
                    }
                },
            };
            let timespec = left.map(|l| futex::Timespec {
                tv_sec: l.as_secs().min(i64::MAX as u64) as _,
                tv_nsec: l.subsec_nanos() as _,
            });
            let waited = futex::wait(word, futex::Flags::empty(), SLEEPING, timespec.as_ref());
            // Whatever woke it: consume a trigger if there is one, else go round (a wake
            // meant for an earlier wait, or the timeout, which the deadline then ends).
            if word.swap(IDLE, Ordering::SeqCst) == TRIGGERED {
                return Ok(());
            }
            match waited {
                Err(Errno::INTR) => return Err(ListenerWaitError::InterruptSignal),
                Ok(()) | Err(Errno::AGAIN) | Err(Errno::TIMEDOUT) => {}
                Err(_) => return Err(ListenerWaitError::InternalFailure),
            }
        }
    }
}

impl<E: EventState, Storage: DynamicStorage<State<E, FutexWord>>>
    HandlerInterface<E, FutexWord, Storage> for FutexNotifier<E, Storage>
{
    fn open(
        _name: &FileName,
        _config: &Configuration,
        mgmt: &FutexWord,
    ) -> Result<Self, NotifierOpenError> {
        Ok(FutexNotifier {
            word: NonNull::from(&mgmt.word),
            _marker: core::marker::PhantomData,
        })
    }

    fn notify(&self) -> Result<(), NotifierNotifyError> {
        if self.word().swap(TRIGGERED, Ordering::SeqCst) == SLEEPING {
            // A waiter gone since (its process ended) makes this wake nobody: no error.
            futex::wake(self.word(), futex::Flags::empty(), 1)
                .map_err(|_| NotifierNotifyError::InternalFailure)?;
        }
        Ok(())
    }
}

impl<E: EventState, Storage: DynamicStorage<State<E, FutexWord>>>
    WaiterInterface<E, FutexWord, Storage> for FutexWaiter<E, Storage>
{
    const IS_FILE_DESCRIPTOR_BASED: bool = false;

    // The word lives in iceoryx2's segment, which iceoryx2 removes: nothing else to remove.
    unsafe fn remove(
        _name: &FileName,
        _config: &Configuration,
    ) -> Result<bool, NamedConceptRemoveError> {
        Ok(true)
    }

    fn remove_path_hint(_value: &Path) -> Result<(), NamedConceptPathHintRemoveError> {
        Ok(())
    }

    fn create(
        _name: &FileName,
        _config: &Configuration,
        mgmt: &mut MaybeUninit<FutexWord>,
    ) -> Result<Self, ListenerCreateError> {
        let mgmt = mgmt.write(FutexWord {
            word: AtomicU32::new(IDLE),
        });
        Ok(FutexWaiter {
            word: NonNull::from(&mgmt.word),
            _marker: core::marker::PhantomData,
        })
    }

    fn try_wait(&self) -> Result<(), ListenerWaitError> {
        self.word().store(IDLE, Ordering::SeqCst);
        Ok(())
    }

    fn timed_wait(&self, timeout: Duration) -> Result<(), ListenerWaitError> {
        self.wait(Some(timeout))
    }

    fn blocking_wait(&self) -> Result<(), ListenerWaitError> {
        self.wait(None)
    }

    fn empty_buffer(&self) -> Result<(), ListenerWaitError> {
        // The ids notified so far are in the bit set, drained next.
        self.word().store(IDLE, Ordering::SeqCst);
        Ok(())
    }
}

/// The event concept: iceoryx2's shared-memory counting bit set of event ids, woken by a
/// futex.
pub type FutexShmCountingBitSet = EventImpl<
    RelocatableCountingBitSet,
    FutexWord,
    FutexStorage,
    FutexNotifier<RelocatableCountingBitSet, FutexStorage>,
    FutexWaiter<RelocatableCountingBitSet, FutexStorage>,
>;

/// Where each listener's bit set and futex word live: POSIX shared memory.
pub type FutexStorage =
    dynamic_storage::posix_shared_memory::Storage<State<RelocatableCountingBitSet, FutexWord>>;

/// iceoryx2's `ipc::Service`, every concept its own, but events woken by a futex
/// ([`FutexShmCountingBitSet`]). Every process of a swarm must use it: an event service
/// made with one event concept cannot be opened with another.
#[derive(Debug, Clone)]
pub struct Service {}

impl iceoryx2::service::Service for Service {
    type StaticStorage = static_storage::recommended::Ipc;
    type ConfigSerializer = serialize::recommended::Recommended;
    type PersistentDynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
        dynamic_storage::recommended::PersistentIpc<T>;
    type Bag = bag::recommended::Recommended;
    type DynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
        dynamic_storage::recommended::Ipc<T>;
    type ServiceNameHasher = hash::recommended::Recommended;
    type SharedMemory = shared_memory::recommended::Ipc<PoolAllocator>;
    type ResizableSharedMemory = resizable_shared_memory::recommended::Ipc<PoolAllocator>;
    type Connection = zero_copy_connection::recommended::Ipc;
    type Event = FutexShmCountingBitSet;
    type Monitoring = monitoring::recommended::Ipc;
    type Reactor = reactor::recommended::Ipc;
    type ArcThreadSafetyPolicy<T: Send + Debug + Abandonable> =
        arc_sync_policy::single_threaded::SingleThreaded<T>;
    type BlackboardMgmt<KeyType: Send + Sync + Debug + ZeroCopySend + 'static> =
        dynamic_storage::recommended::Ipc<KeyType>;
    type BlackboardPayload = shared_memory::recommended::Ipc<BumpAllocator>;
    type UniqueId = iceoryx2::unique_id_generator::unique_system_id::UniqueSystemId;
}

impl iceoryx2::service::internal::ServiceInternal<Service> for Service {}
