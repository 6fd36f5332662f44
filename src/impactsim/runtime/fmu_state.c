/* FMU state: the whole instance state is one block (StateHead + arrays), so get/set and
 * (de)serialization are memcpy's and a restore is bit-exact. A serialized state carries a magic
 * number, its size and a hash of the instantiation token, and is rejected for other models. */
#include <stdlib.h>
#include <string.h>

#include "instance.h"

#define STATE_MAGIC 0x494d5331u /* "IMS1" */

static unsigned hash_token(const char *s)
{
    unsigned h = 2166136261u; /* FNV-1a */
    for (; s && *s; s++) h = (h ^ (unsigned char)*s) * 16777619u;
    return h;
}

void inst_state_stamp(Instance *I)
{
    I->s->magic = STATE_MAGIC;
    I->s->token_hash = hash_token(I->mi->token);
}

int inst_state_get(Instance *I, void **state)
{
    if (!*state) *state = malloc(I->s->nbytes);
    if (!*state) return ST_ERROR;
    memcpy(*state, I->s, I->s->nbytes);
    return ST_OK;
}

static int state_ok(const Instance *I, const StateHead *h)
{
    if (!h || h->magic != STATE_MAGIC || h->nbytes != I->s->nbytes ||
        h->token_hash != I->s->token_hash) {
        inst_log(I, ST_ERROR, "logStatusError", "FMU state does not belong to this model");
        return 0;
    }
    return 1;
}

int inst_state_set(Instance *I, const void *state)
{
    if (!state_ok(I, (const StateHead *)state)) return ST_ERROR;
    memcpy(I->s, state, I->s->nbytes);
    return ST_OK;
}

void inst_state_free(void *state) { free(state); }

size_t inst_state_size(const Instance *I) { return I->s->nbytes; }

int inst_state_serialize(Instance *I, const void *state, unsigned char *buf, size_t size)
{
    if (!state_ok(I, (const StateHead *)state) || size < I->s->nbytes) return ST_ERROR;
    memcpy(buf, state, I->s->nbytes);
    return ST_OK;
}

int inst_state_deserialize(Instance *I, const unsigned char *buf, size_t size, void **state)
{
    StateHead h;
    if (size != I->s->nbytes) {
        inst_log(I, ST_ERROR, "logStatusError", "serialized FMU state has %zu bytes, not %zu",
                 size, I->s->nbytes);
        return ST_ERROR;
    }
    memcpy(&h, buf, sizeof h); /* buf need not be aligned */
    if (!state_ok(I, &h)) return ST_ERROR;
    if (!*state) *state = malloc(size);
    if (!*state) return ST_ERROR;
    memcpy(*state, buf, size);
    return ST_OK;
}
