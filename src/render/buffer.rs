//! Grow-only GPU buffers updated with `queue.write_buffer`.

/// A GPU buffer reused between frames: it is re-created only when the data outgrows it
/// (to the next power of two), otherwise updated in place.
#[derive(Debug)]
pub struct GrowBuffer {
    label: &'static str,
    usage: wgpu::BufferUsages,
    buffer: wgpu::Buffer,
    capacity: u64,
    len: u64,
    reallocations: u64,
}

impl GrowBuffer {
    /// Smallest buffer created, in bytes.
    pub const MIN_CAPACITY: u64 = 4096;

    /// A buffer of [`Self::MIN_CAPACITY`] bytes; `COPY_DST` is added to `usage`.
    #[must_use]
    pub fn new(device: &wgpu::Device, label: &'static str, usage: wgpu::BufferUsages) -> Self {
        let usage = usage | wgpu::BufferUsages::COPY_DST;
        let buffer = create(device, label, usage, Self::MIN_CAPACITY);
        Self {
            label,
            usage,
            buffer,
            capacity: Self::MIN_CAPACITY,
            len: 0,
            reallocations: 0,
        }
    }

    /// Uploads `bytes` to the start of the buffer, growing it first if needed.
    pub fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bytes: &[u8]) {
        let len = bytes.len() as u64;
        if len > self.capacity {
            let capacity = len.next_power_of_two().max(Self::MIN_CAPACITY);
            self.buffer = create(device, self.label, self.usage, capacity);
            self.capacity = capacity;
            self.reallocations += 1;
        }
        // write_buffer needs a multiple of 4 bytes; every uploaded type is.
        if len > 0 && len % wgpu::COPY_BUFFER_ALIGNMENT == 0 {
            queue.write_buffer(&self.buffer, 0, bytes);
        }
        self.len = len;
    }

    /// The buffer.
    #[must_use]
    pub fn buffer(&self) -> &wgpu::Buffer {
        &self.buffer
    }

    /// The bytes written last.
    #[must_use]
    pub fn slice(&self) -> Option<wgpu::BufferSlice<'_>> {
        (self.len > 0).then(|| self.buffer.slice(0..self.len))
    }

    /// Bytes written by the last [`Self::write`].
    #[must_use]
    pub fn len(&self) -> u64 {
        self.len
    }

    /// Whether the last write was empty.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Current size of the GPU buffer in bytes.
    #[must_use]
    pub fn capacity(&self) -> u64 {
        self.capacity
    }

    /// How many times the buffer was re-created to grow.
    #[must_use]
    pub fn reallocations(&self) -> u64 {
        self.reallocations
    }
}

fn create(
    device: &wgpu::Device,
    label: &'static str,
    usage: wgpu::BufferUsages,
    size: u64,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage,
        mapped_at_creation: false,
    })
}
