# cython: language_level=3, boundscheck=False, wraparound=False
"""A JPEG decoded to grey, row by row, with the rows decoded so far readable while it runs.

The machine's libjpeg-turbo (``libjpeg62-turbo``, the header ``jpeglib.h``), strict as
:func:`simplejpeg.decode_jpeg` with ``strict=True``: a warning ("Corrupt JPEG data: ...",
"Premature end of JPEG file") is an error. The decoded grey values are those of libjpeg-turbo's
default (``JDCT_ISLOW``) decoding, the same as simplejpeg's, byte for byte.

:class:`RowDecoder` decodes in one call that releases the GIL (:meth:`RowDecoder.run`, meant for a
worker thread) and publishes how many rows are final (:attr:`RowDecoder.rows_done`) after each
group of rows libjpeg returns, so that another thread can measure the top of an image while its
bottom is still being decoded (:mod:`formcheck.files.inputs`).
"""

import numpy as np

cdef extern from *:
    """
    #include <stdio.h>
    #include <string.h>
    #include <setjmp.h>
    #include <jpeglib.h>

    struct fc_jpeg_err {
        struct jpeg_error_mgr pub;
        jmp_buf jump;
        char msg[JMSG_LENGTH_MAX];
    };

    static void fc_jpeg_error_exit(j_common_ptr c) {
        struct fc_jpeg_err *e = (struct fc_jpeg_err *)c->err;
        (*c->err->format_message)(c, e->msg);
        longjmp(e->jump, 1);
    }

    /* strict: a warning (level -1) ends the decoding as an error; trace messages are dropped */
    static void fc_jpeg_emit(j_common_ptr c, int level) {
        struct fc_jpeg_err *e = (struct fc_jpeg_err *)c->err;
        if (level < 0) {
            (*c->err->format_message)(c, e->msg);
            longjmp(e->jump, 1);
        }
    }

    static int fc_rows_done(volatile int *rows) { return __atomic_load_n(rows, __ATOMIC_ACQUIRE); }

    /* 0 on success; -1 with the libjpeg message in msg; -2 when the size is not width x height */
    static int fc_decode_gray(const unsigned char *data, unsigned long n, unsigned char *out,
                              long stride, int width, int height, volatile int *rows,
                              char *msg, int msglen) {
        struct jpeg_decompress_struct ci;
        struct fc_jpeg_err e;
        JSAMPROW group[16];
        int k, m;
        ci.err = jpeg_std_error(&e.pub);
        e.pub.error_exit = fc_jpeg_error_exit;
        e.pub.emit_message = fc_jpeg_emit;
        e.msg[0] = 0;
        if (setjmp(e.jump)) {
            jpeg_destroy_decompress(&ci);
            strncpy(msg, e.msg, msglen - 1);
            msg[msglen - 1] = 0;
            return -1;
        }
        jpeg_create_decompress(&ci);
        jpeg_mem_src(&ci, data, n);
        jpeg_read_header(&ci, TRUE);
        if ((int)ci.image_width != width || (int)ci.image_height != height) {
            jpeg_destroy_decompress(&ci);
            return -2;
        }
        ci.out_color_space = JCS_GRAYSCALE;
        jpeg_start_decompress(&ci);
        while (ci.output_scanline < ci.output_height) {
            m = ci.rec_outbuf_height < 16 ? ci.rec_outbuf_height : 16;
            if (m > (int)(ci.output_height - ci.output_scanline)) m = ci.output_height - ci.output_scanline;
            for (k = 0; k < m; k++) group[k] = out + (long)(ci.output_scanline + k) * stride;
            jpeg_read_scanlines(&ci, group, (JDIMENSION)m);
            /* the rows are written before the count that says so */
            __atomic_store_n(rows, (int)ci.output_scanline, __ATOMIC_RELEASE);
        }
        jpeg_finish_decompress(&ci);
        jpeg_destroy_decompress(&ci);
        return 0;
    }
    """
    int fc_decode_gray(const unsigned char *data, unsigned long n, unsigned char *out, long stride,
                       int width, int height, volatile int *rows, char *msg, int msglen) nogil
    int fc_rows_done(volatile int *rows) nogil


cdef class RowDecoder:
    """Decode one JPEG to grey (uint8, shape (height, width)) in :attr:`out`, row by row.

    Parameters
    ----------
    data : bytes
        The JPEG file's bytes.
    width, height : int
        The size its header declares (:func:`formcheck.imaging.decode.parse_header`); another size
        is an error.
    """

    cdef volatile int _rows
    cdef bytes _data
    cdef readonly object out
    cdef readonly object error
    cdef bint _ran

    def __init__(self, bytes data, int width, int height):
        if width <= 0 or height <= 0:
            raise ValueError("RowDecoder: width and height must be positive")
        self._data = data
        self.out = np.empty((height, width), np.uint8)
        self._rows = 0
        self.error = None
        self._ran = False

    def run(self):
        """Decode (once; the GIL released). Returns True, or False with :attr:`error` set to why."""
        if self._ran:
            raise RuntimeError("RowDecoder.run: already run")
        self._ran = True
        cdef unsigned char[:, ::1] o = self.out
        cdef const unsigned char* d = self._data
        cdef unsigned long n = len(self._data)
        cdef char msg[256]
        cdef int rc
        cdef int w = o.shape[1], h = o.shape[0]
        msg[0] = 0
        with nogil:
            rc = fc_decode_gray(d, n, &o[0, 0], w, w, h, &self._rows, msg, 256)
        if rc == -2:
            self.error = f"the pixels are not of the header's size ({w}x{h})"
        elif rc != 0:
            self.error = msg.decode("utf-8", "replace") or "libjpeg error"
        return rc == 0

    @property
    def rows_done(self) -> int:
        """Rows of :attr:`out` that hold their final values (from the top)."""
        return fc_rows_done(&self._rows)
